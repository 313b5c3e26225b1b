# visgrasp workspace. `make demo` and `make test` set up what is missing, build, and run.
SHELL := /bin/bash
.SHELLFLAGS := -eo pipefail -c
ROOT := $(abspath .)
VENV := $(ROOT)/.venv
BUILD_DIR ?= build
DEVEL_DIR ?= devel
JOBS ?= 2

export PATH := $(VENV)/bin:/usr/bin:/bin:/usr/sbin:/sbin:$(PATH)
export ROS_HOSTNAME ?= localhost
export ROS_HOME ?= $(ROOT)/.ros_home
export VISGRASP_ROOT := $(ROOT)
export YOLO_CONFIG_DIR := $(ROOT)/.cache/ultralytics
export YOLO_OFFLINE := 1
export YOLO_AUTOINSTALL := false
export MPLCONFIGDIR := $(ROOT)/.cache/matplotlib
export HF_HUB_OFFLINE := 1
export TRANSFORMERS_OFFLINE := 1
export PYTHONDONTWRITEBYTECODE := 1
# numpy's OpenBLAS threads busy-wait between calls: one spinning thread per process took a core.
export OPENBLAS_NUM_THREADS ?= 1

CATKIN_ARGS := --source $(ROOT) --build $(ROOT)/$(BUILD_DIR) -DCATKIN_DEVEL_PREFIX=$(ROOT)/$(DEVEL_DIR) \
  -DPYTHON_EXECUTABLE=$(VENV)/bin/python3 -DPython3_EXECUTABLE=$(VENV)/bin/python3 \
  -DCMAKE_BUILD_TYPE=Release -DCMAKE_EXPORT_COMPILE_COMMANDS=ON -DCATKIN_WHITELIST_PACKAGES=""

.PHONY: setup build test demo bench bench-grasp lint format clean
setup:
	@tools/setup.sh

build: setup
	@mkdir -p $(BUILD_DIR) $(DEVEL_DIR)/lib/python3/dist-packages $(ROS_HOME)
	@touch $(BUILD_DIR)/CATKIN_IGNORE $(DEVEL_DIR)/CATKIN_IGNORE
	catkin_make $(CATKIN_ARGS) -j$(JOBS)

test: build
	@tools/run_tests.sh $(BUILD_DIR) $(DEVEL_DIR)

demo: build
	@tools/demo.sh $(DEVEL_DIR)

bench: build
	@tools/bench.sh $(BUILD_DIR) $(DEVEL_DIR)

bench-grasp: build
	@tools/bench_grasp.sh $(DEVEL_DIR)

# The roslaunch check resolves test nodes too, so the test targets are built first.
lint: build
	@$(MAKE) -C $(BUILD_DIR) tests -j$(JOBS) > /dev/null
	@DEVEL_DIR=$(DEVEL_DIR) tools/lint.sh

format: setup
	@DEVEL_DIR=$(DEVEL_DIR) tools/lint.sh --fix

clean:
	rm -rf $(BUILD_DIR) $(DEVEL_DIR)
