"""The grasp benchmark refuses bad arguments before it launches a stack."""

import sys

import pytest

pytest.importorskip("visgrasp_sim.catalogue")


def run_main(module, monkeypatch, tmp_path, *arguments):
    out = tmp_path / "bench"
    monkeypatch.setattr(sys, "argv", ["grasp_benchmark.py", "--out", str(out), *arguments])
    monkeypatch.setattr(module, "launch_group", lambda *a: pytest.fail("a stack was launched"))
    with pytest.raises(SystemExit) as exit_info:
        module.main()
    assert not out.exists(), "the output folder was made before the arguments were checked"
    return exit_info.value.code


@pytest.mark.parametrize(
    "arguments, message",
    [
        (["--objects", "bottle,roll"], "unknown objects ['roll']"),
        (["--objects", ""], "unknown objects ['']"),
        (["--methods", "visual,visual_fast"], "unknown methods ['visual_fast']"),
        (["--n", "0"], "--n must be >= 1"),
        (["--first-trial", "-1"], "--first-trial >= 0"),
    ],
)
def test_bad_arguments_exit_with_a_usage_error_naming_them(
    grasp_benchmark, monkeypatch, tmp_path, capsys, arguments, message
):
    assert run_main(grasp_benchmark, monkeypatch, tmp_path, *arguments) == 2
    error = capsys.readouterr().err
    assert message in error
    if "objects" in message:
        assert "paper_towel_roll" in error  # the names it would take


def test_every_default_object_is_in_the_catalogue(grasp_benchmark):
    known = grasp_benchmark.catalogue_names()
    assert set(grasp_benchmark.DEFAULT_OBJECTS.split(",")) <= set(known)
    assert grasp_benchmark.SOFT <= set(known)
