"""The grasp benchmark refuses bad arguments before it launches a stack."""

import json
import sys
from types import SimpleNamespace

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


def trial_row(method, name, trial, success=True, compression=0.3):
    return {
        "method": method,
        "object": name,
        "trial": trial,
        "success": success,
        "max_compression": compression,
        "max_slip_m": 0.005,
        "regrasps": 0,
    }


def write_run(folder, rows, commit=None):
    folder.mkdir(parents=True)
    data = {"trials": rows} if commit is None else {"commit": commit, "trials": rows}
    (folder / "grasp_benchmark.json").write_text(json.dumps(data))
    return str(folder)


def merge(module, monkeypatch, out, folders):
    monkeypatch.setattr(
        sys, "argv", ["grasp_benchmark.py", "--merge", ",".join(folders), "--out", str(out)]
    )
    monkeypatch.setattr(module, "launch_group", lambda *a: pytest.fail("a stack was launched"))
    return module.main()


def test_a_run_stamps_its_trials_with_the_commit_it_ran_at(grasp_benchmark, monkeypatch, tmp_path):
    out = tmp_path / "bench"
    monkeypatch.setattr(grasp_benchmark, "source_commit", lambda: "abc1234-dirty")
    monkeypatch.setattr(
        grasp_benchmark, "launch_group", lambda group, args, part: [trial_row("visual", "can", 0)]
    )
    monkeypatch.setattr(
        sys,
        "argv",
        [
            "grasp_benchmark.py",
            "--out",
            str(out),
            "--objects",
            "can",
            "--methods",
            "visual",
            "--n",
            "1",
        ],
    )
    assert grasp_benchmark.main() == 0
    data = json.loads((out / "grasp_benchmark.json").read_text())
    assert data["commit"] == "abc1234-dirty"
    assert [r["commit"] for r in data["trials"]] == ["abc1234-dirty"]
    assert "at abc1234-dirty" in (out / "grasp_benchmark.md").read_text()


def test_merged_runs_make_one_table_that_names_their_commits(
    grasp_benchmark, monkeypatch, tmp_path
):
    first = write_run(
        tmp_path / "first",
        [trial_row("visual", "mozzarella", k, compression=0.30) for k in range(2)]
        + [trial_row("fixed_width", "mozzarella", 0, compression=0.40)],
        commit="aaaaaaa",
    )
    second = write_run(
        tmp_path / "second",
        [trial_row("visual", "mozzarella", 2, success=False, compression=0.36)],
    )
    out = tmp_path / "merged"
    assert merge(grasp_benchmark, monkeypatch, out, [first, second]) == 0
    data = json.loads((out / "grasp_benchmark.json").read_text())
    visual = next(s for s in data["stats"] if s["method"] == "visual")
    assert visual["trials"] == 3
    assert visual["success_rate"] == pytest.approx(2 / 3)
    assert visual["peak_compression"] == pytest.approx(0.36)
    assert data["commits"] == ["aaaaaaa", "unknown"]  # the second run predates the stamp
    markdown = (out / "grasp_benchmark.md").read_text()
    assert "2 commits: aaaaaaa, unknown" in markdown
    assert "| mozzarella | visual | 3 | 67% | 0.360 |" in markdown
    assert "0.90x" in markdown  # peak 0.36 vs the fixed-width close's 0.40


def test_the_table_gives_the_sims_own_peak_squeeze_where_the_trials_have_it(
    grasp_benchmark, monkeypatch, tmp_path
):
    rows = [trial_row("fixed_width", "lettuce", k, compression=0.3997) for k in range(3)]
    rows[0]["sim_peak_squeeze"], rows[1]["sim_peak_squeeze"] = 0.4012, 0.35
    old = [trial_row("fixed_width", "mozzarella", 0, compression=0.31)]  # before the field
    out = tmp_path / "merged"
    folders = [write_run(tmp_path / "new", rows), write_run(tmp_path / "old", old)]
    assert merge(grasp_benchmark, monkeypatch, out, folders) == 0
    markdown = (out / "grasp_benchmark.md").read_text()
    assert "| lettuce | fixed_width | 3 | 100% | 0.400 | 0.400 | 0.401 |" in markdown
    assert "| mozzarella | fixed_width | 1 | 100% | 0.310 | 0.310 | n/a |" in markdown


def test_the_placed_columns_compare_only_the_trials_that_were_placed(
    grasp_benchmark, monkeypatch, tmp_path
):
    rows = [
        trial_row("visual", "mozzarella", 0, compression=0.28),
        trial_row("visual", "mozzarella", 1, compression=0.32),
        trial_row("visual", "mozzarella", 2, success=False, compression=0.45),  # crushed
        trial_row("fixed_width", "mozzarella", 0, compression=0.30),
        trial_row("fixed_width", "mozzarella", 1, success=False, compression=0.50),
        trial_row("visual", "croissant", 0, compression=0.36),
        trial_row("fixed_width", "croissant", 0, success=False, compression=0.21),  # not lifted
    ]
    out = tmp_path / "merged"
    assert merge(grasp_benchmark, monkeypatch, out, [write_run(tmp_path / "run", rows)]) == 0
    data = json.loads((out / "grasp_benchmark.json").read_text())
    visual = next(
        s for s in data["stats"] if s["method"] == "visual" and s["object"] == "mozzarella"
    )
    assert visual["placed_mean_compression"] == pytest.approx(0.30)
    markdown = (out / "grasp_benchmark.md").read_text()
    # peaks over all trials 0.45 / 0.50; the placed trials' means 0.300 / 0.300
    assert "| 0.90x | 0.300 | 1.00x |" in markdown
    assert "| 1.71x | 0.360 | n/a (fixed_width placed none) |" in markdown


def test_rigid_objects_squeezed_by_no_method_get_no_ratio(grasp_benchmark, monkeypatch, tmp_path):
    rows = [
        trial_row("fixed_width", "can", 0, compression=0.0),
        trial_row("force", "can", 0, compression=0.0),
    ]
    out = tmp_path / "merged"
    assert merge(grasp_benchmark, monkeypatch, out, [write_run(tmp_path / "run", rows)]) == 0
    markdown = (out / "grasp_benchmark.md").read_text()
    assert "| n/a | 0.000 | n/a |" in markdown  # no division by the baseline's zero


def test_a_merge_refuses_a_trial_two_runs_both_hold(grasp_benchmark, monkeypatch, tmp_path, capsys):
    first = write_run(tmp_path / "first", [trial_row("visual", "can", 3)])
    second = write_run(tmp_path / "second", [trial_row("visual", "can", 3)])
    out = tmp_path / "merged"
    assert merge(grasp_benchmark, monkeypatch, out, [first, second]) == 2
    assert "visual can trial 3 is in both" in capsys.readouterr().err
    assert not out.exists()


@pytest.mark.parametrize("content", ["", "[1, 2]", '{"trials": [{"method": "visual"}]}', None])
def test_a_merge_refuses_a_folder_without_a_benchmark_result(
    grasp_benchmark, monkeypatch, tmp_path, capsys, content
):
    folder = tmp_path / "run"
    folder.mkdir()
    if content is not None:
        (folder / "grasp_benchmark.json").write_text(content)
    assert merge(grasp_benchmark, monkeypatch, tmp_path / "merged", [str(folder)]) == 2
    assert "not a grasp benchmark result" in capsys.readouterr().err


def test_the_trial_plan_stops_at_shutdown_instead_of_failing_the_trials_left(
    grasp_benchmark, capsys
):
    args = SimpleNamespace(objects="lettuce,paper_towel_roll", first_trial=3, n=2)
    assert list(grasp_benchmark.trial_plan(args, lambda: False)) == [
        ("lettuce", 3),
        ("lettuce", 4),
        ("paper_towel_roll", 3),
        ("paper_towel_roll", 4),
    ]
    calls = iter([False, False, True])
    assert list(grasp_benchmark.trial_plan(args, lambda: next(calls))) == [
        ("lettuce", 3),
        ("lettuce", 4),
    ]
    assert "the trials left are not run" in capsys.readouterr().err
