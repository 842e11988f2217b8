"""Every option is checked where it is parsed: a bad value exits 1 with a message naming
the option and its valid range, before any work starts and without a traceback."""

from __future__ import annotations

from pathlib import Path

import pytest
from conftest import TINY, write_stl_folder
from conftest import run_command as run
from hypothesis import HealthCheck, event, example, given, settings
from hypothesis import strategies as st

from furniplan.cli import ExitCode, build_parser

pytestmark = pytest.mark.usefixtures("no_command_deadline")


@pytest.fixture(scope="module")
def tiny(tmp_path_factory) -> Path:
    return write_stl_folder(tmp_path_factory.mktemp("tiny") / "tiny", TINY)


@pytest.mark.parametrize(
    "option, value, says",
    [
        ("--timeout", "-5", "--timeout: -5: give a finite number of seconds > 0"),
        ("--timeout", "0", "--timeout: 0: give a finite number of seconds > 0"),
        ("--timeout", "nan", "--timeout: nan: give a finite number of seconds > 0"),
        ("--timeout", "inf", "--timeout: inf: give a finite number of seconds > 0"),
        ("--timeout", "soon", "--timeout: 'soon' is not a number"),
        ("--seed", "1.5", "--seed: '1.5' is not an integer; give an integer from 0 to"),
        ("--seed", "-1", "--seed: -1: give an integer from 0 to 4294967295"),
        ("--seed", str(2**40), "give an integer from 0 to 4294967295"),
        ("--cup", "0.03", "--cup: 0.03: the suction cup diameter is in millimetres, from 5 to"),
        ("--cup", "nan", "--cup: nan: the suction cup diameter is in millimetres"),
        ("--units", "inch", "--units: invalid choice: 'inch' (choose from"),
        ("--up", "w", "--up: invalid choice: 'w' (choose from"),
        ("--staging", "no_such.json", "--staging: no_such.json: no such file"),
    ],
)
def test_a_bad_plan_option_exits_1_naming_it(tiny, tmp_path, capsys, option, value, says):
    out = tmp_path / "out"
    code = run(["plan", str(tiny), "--no-arms", "--out", str(out), option, value])
    err = capsys.readouterr().err
    assert code == ExitCode.INPUT
    assert says in err
    assert "Traceback" not in err
    assert not out.exists()


def test_out_naming_an_existing_file_is_refused_and_the_file_left_alone(tiny, tmp_path, capsys):
    keep = tmp_path / "notes.txt"
    keep.write_text("mine")
    before = keep.stat()
    code = run(["plan", str(tiny), "--no-arms", "--out", str(keep)])
    assert code == ExitCode.INPUT
    assert f"--out: {keep}: is a file, not a folder" in capsys.readouterr().err
    assert keep.read_text() == "mine" and keep.stat().st_mtime_ns == before.st_mtime_ns
    code = run(["plan", str(tiny), "--no-arms", "--out", str(keep / "sub")])
    assert code == ExitCode.INPUT
    assert "is a file" in capsys.readouterr().err
    assert keep.read_text() == "mine"


@pytest.mark.parametrize(
    "argv, says",
    [
        (["--workers", "0"], "--workers: 0: give a whole number of parallel tasks from 1"),
        (["--workers", "two"], "--workers: 'two' is not a whole number"),
        (["--timeout", "-1"], "--timeout: -1: give a finite number of seconds > 0"),
        (["--seed", "x"], "--seed: 'x' is not an integer"),
        (["--ray", "not an address"], "--ray: 'not an address': give no address"),
        (["--units", "ft"], "--units: invalid choice"),
    ],
)
def test_a_bad_batch_option_exits_1_naming_it(tiny, tmp_path, capsys, argv, says):
    code = run(["batch", str(tiny), "--out", str(tmp_path / "b"), *argv])
    assert code == ExitCode.INPUT
    assert says in capsys.readouterr().err
    assert not (tmp_path / "b").exists()


def test_good_batch_options_parse():
    args = build_parser().parse_args(
        ["batch", "x", "--out", "o", "--workers", "2", "--ray", "ray://head:10001"]
    )
    assert args.workers == 2 and args.ray == "ray://head:10001"


@pytest.mark.parametrize(
    "tool", ["A=suction,A=2f85", "a=2f85,A=2f85", "A=suction,B=2f85,B=2f140", "B=2f85,b=2f85"]
)
def test_a_tool_naming_an_arm_twice_exits_1_naming_the_option(tiny, tmp_path, capsys, tool):
    code = run(["plan", str(tiny), "--no-arms", "--out", str(tmp_path / "o"), "--tool", tool])
    err = capsys.readouterr().err
    assert code == ExitCode.INPUT
    assert f"--tool: {tool!r}: arm " in err and "is named twice" in err
    assert "Traceback" not in err
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize(
    "command, first, second",
    [
        ("plan", ["--tool", "suction"], ["--tool", "2f85"]),
        ("plan", ["--seed", "1"], ["--seed", "2"]),
        ("plan", ["--units", "mm"], ["--units", "cm"]),
        ("plan", ["--timeout", "60"], ["--timeout", "90"]),
        ("plan", ["--cup", "20"], ["--cup", "30"]),
        ("plan", ["--orientation", "auto"], ["--orientation", "as-is"]),
        ("batch", ["--workers", "1"], ["--workers", "2"]),
        ("batch", ["--tool", "A=suction,B=2f85"], ["--tool", "A=2f85,B=suction"]),
    ],
)
def test_an_option_given_twice_with_different_values_exits_1_naming_it(
    tiny, tmp_path, capsys, command, first, second
):
    out = tmp_path / "o"
    code = run([command, str(tiny), "--out", str(out), *first, *second])
    err = capsys.readouterr().err
    assert code == ExitCode.INPUT
    assert f"{first[0]}: given twice, as " in err and "give it once" in err
    assert "Traceback" not in err
    assert not out.exists()


def test_an_option_given_twice_with_the_same_value_is_taken():
    args = build_parser().parse_args(
        ["plan", "x", "--seed", "3", "--seed", "3", "--tool", "2f85", "--tool", "2f85"]
    )
    assert args.seed == 3 and args.tool == "2f85"
    assert not any(k.startswith("_") for k in vars(args)), "no bookkeeping left in the args"


def test_validate_takes_a_timeout(capsys):
    assert run(["validate", "plan.json", "--timeout", "0"]) == ExitCode.INPUT
    assert "--timeout: 0: give a finite number of seconds > 0" in capsys.readouterr().err


# Values a user might type: good ones (often, so that some runs plan), out of range,
# not numbers, odd floats.
_BAD = ["0", "-5", "nan", "inf", "-inf", "", "abc", "4294967296", "0x10", "1e400"]
_TIMEOUTS = st.sampled_from(["60", "60", "60", "2.5", "1e9", *_BAD])
_SEEDS = st.sampled_from(["0", "0", "0", "7", "4294967295", "1.5", *_BAD])
_CUPS = st.sampled_from(["30", "30", "30", "20", "5", "200", "0.03", *_BAD])
_TOOL_NAMES = ("suction", "2f85", "2f140")
_TOOLS = st.one_of(
    st.sampled_from(["suction", "2f85", "2F-85", "A=suction,B=2f85", "vacuum", "", ",", "A="]),
    st.lists(
        st.tuples(st.sampled_from(["A", "B", "a", "C", ""]), st.sampled_from([*_TOOL_NAMES, "x"])),
        min_size=1,
        max_size=3,
    ).map(lambda items: ",".join(f"{arm}={tool}" for arm, tool in items)),
)
_OUT_KINDS = st.sampled_from(
    ["none", "none", "new", "nested", "file", "under-file", "existing-dir"]
)


@settings(
    max_examples=25,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(
    timeout=_TIMEOUTS,
    seed=_SEEDS,
    cup=_CUPS,
    units=st.sampled_from(["mm", "mm", "auto", "cm", "m", "km", ""]),
    up=st.sampled_from(["z", "z", "x", "y", "-z"]),
    out=_OUT_KINDS,
    tool=_TOOLS,
)
@example(timeout="1e9", seed="0", cup="30", units="mm", up="z", out="new", tool="suction")
def test_random_option_values_never_give_a_traceback(
    tiny, tmp_path_factory, capsys, timeout, seed, cup, units, up, out, tool
):
    root = tmp_path_factory.mktemp("opts")
    (root / "file").write_text("keep")
    (root / "dir").mkdir()
    where = {
        "new": root / "new",
        "nested": root / "a" / "b",
        "file": root / "file",
        "under-file": root / "file" / "x",
        "existing-dir": root / "dir",
    }
    argv = ["plan", str(tiny), "--no-arms", "--quiet", "--timeout", timeout, "--seed", seed]
    argv += ["--cup", cup, "--units", units, "--up", up, "--tool", tool]
    if out != "none":
        argv += ["--out", str(where[out])]
    code = run(argv)  # any exception but the CLI's own exits fails the test
    event(f"exit {code}")
    err = capsys.readouterr().err
    assert code in (0, 1, 2, 3)
    assert "Traceback" not in err
    if not _tool_is_valid(tool):  # refused, by its name unless another option failed first
        assert code == ExitCode.INPUT, err
    elif "--tool: " in err:
        raise AssertionError(f"--tool {tool!r} is valid, yet refused: {err}")
    assert (root / "file").read_text() == "keep"
    if code == ExitCode.INPUT and out in ("new", "nested"):
        assert not where[out].exists(), "a refused run leaves no output behind"


def _tool_is_valid(text: str) -> bool:
    """The rule of ``--tool``, written out on its own: one tool name, or ARM=TOOL items
    with each of the arms A and B (any case) named at most once."""
    known = {t.replace("-", "").lower() for t in _TOOL_NAMES}
    if "=" not in text:
        return text.replace("-", "").lower().strip() in known
    arms = []
    for item in text.split(","):
        arm, sep, name = item.partition("=")
        if not sep or arm.strip().upper() not in ("A", "B") or name.strip().lower() not in known:
            return False
        arms.append(arm.strip().upper())
    return len(arms) == len(set(arms))


@settings(max_examples=200, deadline=None)
@given(tool=_TOOLS)
def test_every_tool_string_is_taken_or_refused_by_its_rule(tool):
    try:
        args = build_parser().parse_args(["plan", "x", "--tool", tool])
    except SystemExit as e:
        assert e.code == ExitCode.INPUT
        assert not _tool_is_valid(tool), f"--tool {tool!r} is valid, yet refused"
    else:
        assert _tool_is_valid(tool), f"--tool {tool!r} breaks the rule, yet was taken"
        assert args.tool == tool
