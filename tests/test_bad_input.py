"""Every class of bad input (issue 13): one line on stderr naming the file and key (or the
option), exit status 2, no traceback, nothing written. One parametrized test per class, each
with several cases; the commands run in-process (typer's CliRunner) so that a case costs
milliseconds, and the unexpected-exception check is the runner's: an exception other than
SystemExit is a traceback the user would have seen.
"""

import copy
import json
import os
from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner

from helpers import PAPER_BASE
from navbench.cli import main as cli

SHORT = {
    "extends": str(PAPER_BASE),
    "name": "bad",
    "duration_s": 120.0,
    "metrics": {"eval_start_s": 0.0, "record_interval_s": 1.0},
}


def invoke(args, cwd: Path):
    """Run the CLI in cwd; returns the result after the common assertions of every case:
    exit 2, no traceback (only SystemExit escaped), exactly one stderr line."""
    old = os.getcwd()
    os.chdir(cwd)
    try:
        res = CliRunner().invoke(cli.app, [str(a) for a in args])
    finally:
        os.chdir(old)
    assert res.exit_code == 2, (res.exit_code, res.stdout, res.stderr, res.exception)
    assert isinstance(res.exception, SystemExit), repr(res.exception)
    assert "Traceback" not in res.stderr and "Traceback" not in res.stdout
    lines = res.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), res.stderr
    return res


def snapshot(root: Path) -> set:
    return {p.relative_to(root) for p in root.rglob("*")}


def check(tmp_path: Path, args, names: list[str]):
    """invoke + every name in the stderr line + nothing written under tmp_path."""
    before = snapshot(tmp_path)
    res = invoke(args, tmp_path)
    for name in names:
        assert name in res.stderr, (name, res.stderr)
    assert snapshot(tmp_path) == before, snapshot(tmp_path) - before
    return res


def write(path: Path, data, raw: bytes | None = None) -> Path:
    path.write_bytes(raw if raw is not None else yaml.safe_dump(data, sort_keys=False).encode())
    return path


def short_text(extra: str = "") -> str:
    return (
        f"extends: {PAPER_BASE}\nname: bad\nduration_s: 120.0\n"
        f"metrics: {{eval_start_s: 0.0, record_interval_s: 1.0}}\n{extra}"
    )


COMMANDS = [["validate"], ["run", "--executor", "serial", "--out", "runs"]]
SET_COMMANDS = COMMANDS + [["simulate", "--out", "sim"]]  # every command that takes --set


# ---------------------------------------------------------------- files that are not UTF-8 text


@pytest.mark.parametrize("command", COMMANDS, ids=["validate", "run"])
@pytest.mark.parametrize(
    "raw",
    [
        short_text("row: caf\xe9\n").encode("latin-1"),  # Latin-1
        short_text().encode("utf-16"),  # UTF-16 with a BOM
        short_text().encode("utf-16-le"),
        bytes(range(256)) * 4,  # binary
        b"\x89PNG\r\n\x1a\n" + os.urandom(64),
    ],
    ids=["latin1", "utf16", "utf16le", "binary", "png"],
)
def test_files_that_are_not_utf8(tmp_path, command, raw):
    cfg = write(tmp_path / "enc.yaml", None, raw)
    check(tmp_path, [command[0], cfg, *command[1:]], [str(cfg.name)])


def test_utf8_with_nul_is_refused_in_one_line(tmp_path):
    cfg = write(tmp_path / "nul.yaml", None, short_text("row: a\x00b\n").encode())
    check(tmp_path, ["validate", cfg], ["nul.yaml"])


# ---------------------------------------------------------------- very deep nesting


@pytest.mark.parametrize(
    "text",
    [
        "a: " + "[" * 5000 + "]" * 5000,
        "a: " + "{b: " * 3000 + "1" + "}" * 3000,
        "".join("  " * i + f"k{i}:\n" for i in range(200)) + "  " * 200 + "1\n",
        "a: " + "[" * 40 + "]" * 40,
    ],
    ids=["flow-lists", "flow-maps", "block-maps", "just-too-deep"],
)
def test_very_deep_nesting(tmp_path, text):
    cfg = write(tmp_path / "deep.yaml", None, text.encode())
    check(tmp_path, ["validate", cfg], ["deep.yaml", "nested"])


# ---------------------------------------------------------------- inf, nan and absurd magnitudes


@pytest.mark.parametrize(
    "key,value",
    [
        ("duration_s", ".inf"),
        ("duration_s", "1.0e+308"),
        ("duration_s", "1.0e+12"),
        ("imu.rate_hz", ".inf"),
        ("imu.rate_hz", "1.0e+308"),
        ("beidou.interval_s", "1.0e+308"),
        ("beidou.interval_s", "1.0e-300"),
        ("dvl.interval_s", ".inf"),
        ("fusion.tick_s", "1.0e-308"),
        ("fusion.sins_interval_s", "1.0e-300"),
        ("metrics.record_interval_s", "1.0e+308"),
        ("log.rate_hz", ".inf"),
        ("beidou.latency_s", "1.0e+308"),
    ],
)
def test_infinite_or_absurd_rates_intervals_durations(tmp_path, key, value):
    cfg = write(tmp_path / "c.yaml", SHORT)
    check(tmp_path, ["validate", cfg, "--set", f"{key}={value}"], ["c.yaml", key.split(".")[0]])


@pytest.mark.parametrize(
    "sets,key",
    [
        # finite magnitudes that once ran into a hang, a traceback or a silent nonsense (a leaf-by-leaf
        # fuzz of the resolved paper config): none is a marine surface vehicle's (docs/config.md)
        (["trajectory.segments.0.accel_north_mps2=-1.0e+300"], "trajectory.segments.0.accel_north_mps2"),
        (["trajectory.segments.0.accel_east_mps2=11.0"], "trajectory.segments.0.accel_east_mps2"),
        (["trajectory.segments.0.accel_east_mps2=3.0"], "trajectory.segments.0"),  # 360 m/s by 120 s
        (["trajectory.segments.8.end_s=1.0e+300"], "trajectory.segments.8.end_s"),
        (["trajectory.pitch.amplitude_deg=60.0", "trajectory.pitch.mean_deg=30.0"], "trajectory.pitch"),
        (["trajectory.heading.mean_deg=1.0e+300"], "trajectory.heading.mean_deg"),
        (["trajectory.roll.amplitude_deg=-1.0e+300"], "trajectory.roll.amplitude_deg"),
        (["trajectory.heading.period_s=1.0e-300"], "trajectory.heading.period_s"),
        (
            [
                "trajectory.start_lat_deg=80.0",
                "duration_s=6000.0",
                "beidou.elevation_mask_deg=-90.0",  # to the pole
                "trajectory.segments=[{start_s: 0, end_s: 3000, accel_north_mps2: 0.0999}, "
                "{start_s: 3000, end_s: 6000}]",
            ],
            "trajectory.segments: the track reaches latitude 89 deg",
        ),
        (["beidou.satellites.2.radius_m=1.0e+300"], "beidou.satellites.2.radius_m"),
        (["beidou.satellites.3.radius_m=1.0e-300"], "beidou.satellites.3.radius_m"),
        (["beidou.satellites.2.inclination_deg=-1.0"], "beidou.satellites.2.inclination_deg"),
        (["beidou.satellites.0.geo_lon_deg=-1.0e+300"], "beidou.satellites.0.geo_lon_deg"),
        (["earth.g0_mps2=1.0e-300"], "earth.g0_mps2"),
        (["initial_errors.lat_deg=1.0e+300"], "initial_errors.lat_deg"),
        (["initial_errors.lat_deg=50.0"], "initial_errors.lat_deg: puts the SINS's start at latitude 95.7796"),
        (["initial_errors.phi_x_deg=-1.0e+300"], "initial_errors.phi_x_deg"),
        (["initial_errors.vN_mps=1.0e+300"], "initial_errors.vN_mps"),
    ],
    ids=lambda v: v if isinstance(v, str) else None,
)
def test_physically_impossible_magnitudes(tmp_path, sets, key):
    cfg = write(tmp_path / "c.yaml", SHORT)
    check(tmp_path, ["validate", cfg, *[a for kv in sets for a in ("--set", kv)]], ["c.yaml", key])


def _numeric_leaves(node, path=()):
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _numeric_leaves(v, (*path, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _numeric_leaves(v, (*path, i))
    elif isinstance(node, (int, float)) and not isinstance(node, bool):
        yield path


@pytest.mark.filterwarnings("error")  # a warning would be a line more on a user's stderr
def test_no_numeric_key_of_the_paper_config_at_1e300_crashes_or_hangs(tmp_path):
    """The class behind the cases above, over the whole config: every numeric leaf of the resolved
    paper config set to +1e300 and to -1e300 in turn is accepted or refused in one line, never a
    traceback, a warning or a hang (10 s per case)."""
    import signal

    resolved = yaml.safe_load(CliRunner().invoke(cli.app, ["validate", str(PAPER_BASE.parent / "table2.yaml")]).stdout)
    leaves = list(_numeric_leaves(resolved))
    assert len(leaves) > 100, len(leaves)

    def hang(*_):
        raise TimeoutError("validate did not finish in 10 s")

    old = signal.signal(signal.SIGALRM, hang)
    try:
        for path in leaves:
            for value in (1e300, -1e300):
                cfg = copy.deepcopy(resolved)
                node = cfg
                for k in path[:-1]:
                    node = node[k]
                node[path[-1]] = value
                f = write(tmp_path / "leaf.yaml", cfg)
                signal.alarm(10)
                res = CliRunner().invoke(cli.app, ["validate", str(f)])
                signal.alarm(0)
                where = (".".join(map(str, path)), value)
                assert res.exit_code in (0, 2) and (res.exception is None or isinstance(res.exception, SystemExit)), (
                    where,
                    repr(res.exception),
                )
                assert res.exit_code == 0 or (res.stderr.count("\n") == 1 and res.stderr.startswith("error: ")), (
                    where,
                    res.stderr,
                )
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


@pytest.mark.parametrize(
    "key",
    [
        "initial_errors.phi_z_deg",
        "initial_errors.lat_deg",
        "initial_errors.vel_e_mps",
        "initial_errors.height_m",
        "beidou.pseudorange_noise_m",
        "trajectory.start_lat_deg",
        "earth.g0_mps2",
    ],
)
@pytest.mark.parametrize("value", [".nan", ".inf", "-.inf"])
def test_non_finite_values_in_any_float_field(tmp_path, key, value):
    cfg = write(tmp_path / "c.yaml", SHORT)
    res = invoke(["validate", cfg, "--set", f"{key}={value}"], tmp_path)
    assert "c.yaml" in res.stderr and (key in res.stderr or "unknown key" in res.stderr), res.stderr
    assert "unknown key" not in res.stderr or key.split(".")[-1] in res.stderr


def test_non_finite_values_written_in_the_file(tmp_path):
    for text in ("initial_errors: {phi_z_deg: .nan}\n", "imu: {gyro_bias_deg_per_h: [.inf, 0.0, 0.0]}\n"):
        cfg = write(tmp_path / "f.yaml", None, short_text(text).encode())
        check(tmp_path, ["validate", cfg], ["f.yaml", "finite"])


# ---------------------------------------------------------------- duplicate keys, aliases


@pytest.mark.parametrize(
    "extra,key",
    [
        ("duration_s: 130.0\n", "duration_s"),
        ("beidou: {interval_s: 0.5, interval_s: 1.0}\n", "interval_s"),
        ("rows:\n- {name: A, name: B}\n", "name"),
        ("sweep: {grid: {beidou.latency_s: [0.0]}, grid: {dvl.interval_s: [0.1]}}\n", "grid"),
    ],
)
def test_duplicate_keys(tmp_path, extra, key):
    cfg = write(tmp_path / "dup.yaml", None, short_text(extra).encode())
    check(tmp_path, ["validate", cfg], ["dup.yaml", "duplicate key", key])


@pytest.mark.parametrize(
    "extra",
    [
        "a: &a [1, 2]\nb: *a\n",
        "x: &x {interval_s: 0.5}\nbeidou: *x\n",
        "".join(f"l{i}: &l{i} [{', '.join([f'*l{i - 1}'] * 9 if i else ['1'] * 9)}]\n" for i in range(9))
        + "sweep: {grid: {beidou.latency_s: *l8}}\n",  # the billion laughs, inside a sweep value
    ],
)
def test_yaml_aliases_are_refused(tmp_path, extra):
    cfg = write(tmp_path / "alias.yaml", None, short_text(extra).encode())
    check(tmp_path, ["validate", cfg], ["alias.yaml", "alias"])


# ---------------------------------------------------------------- absurd batch sizes


@pytest.mark.parametrize(
    "extra,key",
    [
        ("monte_carlo: 1000000000\n", "monte_carlo"),
        ("monte_carlo: 1000001\n", "monte_carlo"),
        (
            "sweep: {grid: {beidou.latency_s: ["
            + ", ".join(["0.0"] * 1000)
            + "], dvl.latency_s: ["
            + ", ".join(["0.0"] * 1001)
            + "]}}\n",
            "sweep",
        ),
        ("monte_carlo: 1000\nsweep: {zip: {beidou.latency_s: [" + ", ".join(["0.0"] * 1001) + "]}}\n", "sweep"),
    ],
)
def test_absurd_monte_carlo_and_sweep_sizes(tmp_path, extra, key):
    cfg = write(tmp_path / "big.yaml", None, short_text(extra).encode())
    for command in COMMANDS:
        check(tmp_path, [command[0], cfg, *command[1:]], ["big.yaml", key])


# ---------------------------------------------------------------- a folder where a file is expected


@pytest.mark.parametrize("where", ["config", "extends", "extends-missing", "extends-empty"])
def test_folder_or_missing_file_where_a_file_is_expected(tmp_path, where):
    (tmp_path / "adir").mkdir()
    if where == "config":
        cfg, names = tmp_path / "adir", ["adir", "folder"]
    elif where == "extends":
        cfg, names = write(tmp_path / "child.yaml", {"extends": "adir", "name": "x"}), ["child.yaml", "adir"]
    elif where == "extends-missing":
        cfg, names = write(tmp_path / "child.yaml", {"extends": "gone.yaml", "name": "x"}), ["child.yaml", "gone.yaml"]
    else:
        cfg, names = write(tmp_path / "child.yaml", {"extends": "", "name": "x"}), ["child.yaml", "extends"]
    for command in COMMANDS:
        check(tmp_path, [command[0], cfg, *command[1:]], names)


# ---------------------------------------------------------------- bad command-line options


@pytest.mark.parametrize(
    "option,value,name",
    [
        ("--no-worker-timeout-s", "nan", "--no-worker-timeout-s"),
        ("--no-worker-timeout-s", "inf", "--no-worker-timeout-s"),
        ("--no-worker-timeout-s", "-1", "--no-worker-timeout-s"),
        ("--scheduler", "not a url", "--scheduler"),
        ("--scheduler", "tcp://127.0.0.1", "--scheduler"),
        ("--scheduler", "http://127.0.0.1:8786", "--scheduler"),
        ("--scheduler", "tcp://127.0.0.1:1", "--scheduler"),  # well formed, nobody listening
        ("--executor", "threads", "--executor"),
        ("--workers", "0", "--workers"),
        ("--out", "afile", "afile"),  # an existing file, refused before any simulation
    ],
)
def test_bad_run_options(tmp_path, option, value, name):
    cfg = write(tmp_path / "c.yaml", SHORT)
    (tmp_path / "afile").write_text("not a folder\n")
    args = ["run", cfg, option, value] + ([] if option == "--out" else ["--out", "runs"])
    check(tmp_path, args, [name])


@pytest.mark.parametrize("value", ["nan", "inf", "0", "-1"])
def test_bad_simulate_options(tmp_path, value):
    cfg = write(tmp_path / "c.yaml", SHORT)
    check(tmp_path, ["simulate", cfg, "--out", "sim", "--truth-rate-hz", value], ["--truth-rate-hz"])


# ---------------------------------------------------------------- damaged run folders


def _fake_run(folder: Path, marker: dict | None = None) -> None:
    from navbench import store

    data = {"series.npz": b"x" * 100, "config.yaml": b"name: e\n"}
    store.write_run(
        folder, data, marker or {"experiment": "e", "row": "", "run_index": 0, "metrics": {}}, lambda f: False
    )


@pytest.mark.parametrize(
    "damage",
    [
        "empty",
        "truncated",
        "foreign-json",
        "list",
        "binary",
        "missing-file",
        "short-file",
        "manifest-empty",
        "manifest-truncated",
        "manifest-foreign",
    ],
)
@pytest.mark.parametrize("command", ["table", "plot"])
def test_damaged_run_folders_are_reported_by_name(tmp_path, damage, command):
    exp = tmp_path / "e"
    _fake_run(exp / "r000")
    (exp / "experiment.json").write_text(json.dumps({"experiment": "e", "runs": ["r000"]}))
    marker, manifest = exp / "r000" / "metrics.json", exp / "experiment.json"
    text = marker.read_text()
    if damage == "empty":
        marker.write_text("")
    elif damage == "truncated":
        marker.write_text(text[: len(text) // 2])
    elif damage == "foreign-json":
        marker.write_text(json.dumps({"name": "something else"}))
    elif damage == "list":
        marker.write_text("[1, 2, 3]")
    elif damage == "binary":
        marker.write_bytes(b"\xff\xfe\x00garbage")
    elif damage == "missing-file":
        (exp / "r000" / "series.npz").unlink()
    elif damage == "short-file":
        (exp / "r000" / "series.npz").write_bytes(b"x" * 10)
    elif damage == "manifest-empty":
        manifest.write_text("")
    elif damage == "manifest-truncated":
        manifest.write_text('{"experiment": "e", "ru')
    else:
        manifest.write_text(json.dumps({"experiment": "e", "runs": "r000"}))
    name = (
        "experiment.json" if damage.startswith("manifest") else ("series.npz" if "file" in damage else "metrics.json")
    )
    check(tmp_path, [command, exp], [name])
    assert not (exp / "figures").exists()


@pytest.mark.parametrize("setup", ["empty-folder", "no-such-folder", "only-incomplete", "a-file"])
def test_plot_and_table_with_nothing_to_show_write_nothing(tmp_path, setup):
    exp = tmp_path / "e"
    if setup == "empty-folder":
        exp.mkdir()
    elif setup == "only-incomplete":
        (exp / "r000").mkdir(parents=True)
        (exp / "r000" / "config.yaml").write_text("name: e\n")
    elif setup == "a-file":
        exp.write_text("x\n")
    for command in (["plot", exp], ["plot", exp, "--out", tmp_path / "figs"], ["table", exp]):
        check(tmp_path, command, ["e"])
    assert not (tmp_path / "figs").exists() and not (exp / "figures").exists()


# ---------------------------------------------------------------- keys that cannot apply, latency, seed


@pytest.mark.parametrize(
    "extra,key",
    [
        ("rows:\n- {name: A, rows: [{name: B}]}\n", "rows.0.rows"),
        ("rows:\n- {name: A, sweep: {grid: {beidou.latency_s: [0.0]}}}\n", "rows.0.sweep"),
        ("rows:\n- {name: A, monte_carlo: 3}\n", "rows.0.monte_carlo"),
        ("rows:\n- {name: A, extends: other.yaml}\n", "extends"),
        ("paper_max_error_m: {north: 1.0, east: 1.0, position: 1.0}\n", "paper_max_error_m"),
        ("sweep: {grid: {monte_carlo: [1, 2]}}\n", "monte_carlo"),
    ],
)
def test_keys_that_cannot_apply_are_refused(tmp_path, extra, key):
    cfg = write(tmp_path / "k.yaml", None, short_text(extra).encode())
    check(tmp_path, ["validate", cfg], ["k.yaml", key])


@pytest.mark.parametrize(
    "key,value,name",
    [
        ("beidou.latency_s", "120.0", "beidou.latency_s"),
        ("beidou.latency_s", "500.0", "beidou.latency_s"),
        ("dvl.latency_s", "1.0e+6", "dvl.latency_s"),
        ("seed", "9223372036854775808", "seed"),  # 2**63: Rerun's metadata drops it
        ("seed", "100000000000000000000000", "seed"),
        ("seed", "-1", "seed"),
    ],
)
def test_latency_beyond_the_run_and_seed_bounds(tmp_path, key, value, name):
    cfg = write(tmp_path / "c.yaml", SHORT)
    check(tmp_path, ["validate", cfg, "--set", f"{key}={value}"], ["c.yaml", name])


def test_the_largest_seed_is_accepted(tmp_path):
    cfg = write(tmp_path / "c.yaml", SHORT)
    res = CliRunner().invoke(cli.app, ["validate", str(cfg), "--set", f"seed={2**63 - 1}"])
    assert res.exit_code == 0, res.stderr


# ---------------------------------------------------------------- one line, naming the file


@pytest.mark.parametrize(
    "text,names",
    [
        ("name: 'two\n\n  lines'\nduration_s: .nan\n", ["m.yaml", "duration_s"]),
        ("name: x\nduration_s: 'a\nb'\n", ["m.yaml", "duration_s"]),
        ("name: [unclosed\n", ["m.yaml", "line"]),
        ("name: x\n\tduration_s: 1\n", ["m.yaml"]),
        ("- a list\n- at the top\n", ["m.yaml", "mapping"]),
    ],
    ids=["quoted-newlines", "multi-line-value", "yaml-error", "tab", "top-level-list"],
)
def test_messages_are_one_line_and_name_the_file(tmp_path, text, names):
    cfg = write(
        tmp_path / "m.yaml",
        None,
        (f"extends: {PAPER_BASE}\n" + text).encode() if not text.startswith("-") else text.encode(),
    )
    for command in COMMANDS:
        res = check(tmp_path, [command[0], cfg, *command[1:]], names)
        assert "<config>" not in res.stderr


def test_a_masked_satellite_names_the_file(tmp_path):
    cfg = write(tmp_path / "mask.yaml", {**SHORT, "beidou": {"elevation_mask_deg": 89.0}})
    for command in COMMANDS:
        res = check(tmp_path, [command[0], cfg, *command[1:]], ["mask.yaml"])
        assert "<config>" not in res.stderr


def test_a_marker_without_a_file_list_is_shown_but_not_verified(tmp_path):
    """A run made before metrics.json listed its files: table accepts it, verify reports it
    (exit 1) and `navbench run` redoes it (runs.is_complete is False)."""
    from navbench import store

    exp = tmp_path / "e"
    _fake_run(exp / "r000")
    marker = exp / "r000" / "metrics.json"
    m = json.loads(marker.read_text())
    del m["files"]
    marker.write_text(json.dumps(m))
    assert store.verify_run(exp / "r000", unlisted_ok=True) is None
    res = CliRunner().invoke(cli.app, ["verify", str(exp)])
    assert res.exit_code == 1 and "missing files" in res.stderr, res.stderr


# ---------------------------------------------------------------- malformed --set, on every command that takes it


@pytest.mark.parametrize("command", SET_COMMANDS, ids=["validate", "run", "simulate"])
@pytest.mark.parametrize(
    "assignment,names",
    [
        ("=5", ["--set =5", "empty key"]),
        (" =5", ["--set =5", "empty key"]),  # the message folds the blank
        ("seed", ["--set seed", "KEY=VALUE"]),
        ("a..b=1", ["--set a..b=1", "empty segment"]),
        ("filter.=1", ["--set filter.=1", "empty segment"]),
        (".seed=1", ["--set .seed=1", "empty segment"]),
        ("filter.kindd=ekf", ["c.yaml", "--set filter.kindd", "unknown key"]),
        ("filter.kind=bogus", ["c.yaml", "--set filter.kind", "bogus"]),
        ("filter={kindd: ekf}", ["c.yaml", "--set filter: filter.kindd", "unknown key"]),
        ("trajectory.segments.20.end_s=1", ["c.yaml", "--set trajectory.segments.20.end_s", "no such list item"]),
        ("sweep.grid.beidou.interval_s=0.5", ["c.yaml", "--set sweep.grid.beidou.interval_s", "valid list (got 0.5)"]),
        ("sweep.grid.beidou.interval_s=[]", ["c.yaml", "--set sweep.grid.beidou.interval_s", "at least 1 item"]),
        (
            "sweep.grid.beidou.interval_s=[0.5,-1]",
            ["c.yaml", "--set sweep.grid.beidou.interval_s", "greater than 0 (got -1)"],
        ),
        ("sweep.grid.beidou.intervl_s=[0.5]", ["c.yaml", "--set sweep.grid.beidou.intervl_s", "unknown key"]),
    ],
)
def test_malformed_or_wrong_set_names_set(tmp_path, command, assignment, names):
    cfg = write(tmp_path / "c.yaml", SHORT)
    res = check(tmp_path, [command[0], cfg, "--set", assignment, *command[1:]], names)
    assert "(top level)" not in res.stderr


# -------------------------------------------------- a bad --grid (issue 23 item 11), on every command that takes it


@pytest.mark.parametrize(
    "command", COMMANDS + [["run", "--plan", "--out", "runs"]], ids=["validate", "run", "run-plan"]
)
@pytest.mark.parametrize(
    "args, key, says",
    [
        (["--grid", "beidou.interval_s"], "beidou.interval_s", "expected KEY=V1,V2,..."),
        (["--grid", "beidou.interval_s="], "beidou.interval_s", "no values"),
        (["--grid", "beidou.interval_s=0.5,,2"], "beidou.interval_s", "an empty value"),
        (["--grid", "=0.5,2"], "=0.5,2", "empty key"),
        (["--grid", "beidou.intervl_s=0.5,2"], "beidou.intervl_s", "unknown key"),
        (
            ["--grid", "beidou.interval_s=0.5,2", "--set", "beidou.interval_s=1"],
            "beidou.interval_s",
            "also set by --set beidou.interval_s=1",
        ),
        (
            ["--grid", "beidou.interval_s=0.5,2", "--set", "beidou={interval_s: 1}"],
            "beidou.interval_s",
            "also set by --set beidou=",
        ),
        (
            ["--grid", "beidou.interval_s=0.5", "--grid", "beidou.interval_s=2"],
            "beidou.interval_s",
            "also set by another --grid",
        ),
        (["--grid", "beidou.interval_s=-1,2"], "beidou.interval_s", "greater than 0 (got -1)"),
        (["--grid", "beidou.interval_s=0.5,0.5"], "beidou.interval_s", "lists 0.5 twice"),
        (["--grid", "beidou.interval_s=a]"], "beidou.interval_s", "valid number (got 'a]')"),
        (["--grid", "monte_carlo=1,2"], "monte_carlo", "cannot be swept"),
        (["--grid", "trajectory.segments.20.end_s=1,2"], "trajectory.segments.20.end_s", "no such list item"),
        (
            ["--set", "sweep.zip.beidou.interval_s=[1,2]", "--grid", "beidou.interval_s=0.5,2"],
            "beidou.interval_s",
            "is also in zip",
        ),
    ],
)
def test_bad_grid_names_grid_and_the_key(tmp_path, command, args, key, says):
    cfg = write(tmp_path / "c.yaml", SHORT)
    check(tmp_path, [command[0], cfg, *args, *command[1:]], [f"--grid {key}", says])


# -------------------------------------------------- an --out that cannot be a folder, on every command that writes


def _plottable(folder: Path, series: bytes | None = None, listed: bool = True) -> None:
    """A complete fake run that `navbench plot` can draw (series.npz with the figures' keys)."""
    import io

    import numpy as np

    from navbench import store
    from navbench.report import results

    if series is None:
        buf = io.BytesIO()
        t = np.arange(5.0)
        np.savez(
            buf,
            t_s=t,
            truth_lat_deg=45 + 1e-4 * t,
            truth_lon_deg=126 + 1e-4 * t,
            est_lat_deg=45 + 1e-4 * t,
            est_lon_deg=126 + 1e-4 * t,
            north_error_m=t,
            east_error_m=-t,
            position_error_m=np.sqrt(2) * t,
        )
        series = buf.getvalue()
    marker = {"experiment": "e", "row": "", "run_index": 0, "metrics": dict.fromkeys(results.METRIC_KEYS, 1.0)}
    store.write_run(folder, {"series.npz": series, "config.yaml": b"name: e\n"}, marker, lambda f: False)
    if not listed:  # a run made before metrics.json listed its files, its series.npz gone
        m = json.loads((folder / store.MARKER).read_text())
        del m["files"]
        (folder / store.MARKER).write_text(json.dumps(m))
        (folder / "series.npz").unlink()
    (folder.parent / "experiment.json").write_text(json.dumps({"experiment": "e", "runs": [folder.name]}))


def test_the_fake_run_plots(tmp_path):
    _plottable(tmp_path / "e" / "r000")
    res = CliRunner().invoke(cli.app, ["plot", str(tmp_path / "e"), "--out", str(tmp_path / "figs")])
    assert res.exit_code == 0, (res.stderr, res.exception)
    assert (tmp_path / "figs" / "track.png").is_file() and (tmp_path / "figs" / "errors.png").is_file()


OUT_DEFAULTS = {"run": "runs", "plot": "e/figures", "plot-compare": "e/figures"}  # simulate's --out is required


@pytest.mark.parametrize(
    "command,out",
    [
        (c, o)
        for c in ["run", "simulate", "plot", "plot-compare"]
        for o in ["afile", "afile/sub"] + ([None] if c in OUT_DEFAULTS else [])
    ],
)
def test_an_out_that_cannot_be_a_folder(tmp_path, command, out):
    """None: the default --out (run: runs, plot: RUNDIR/figures) is a file."""
    default = OUT_DEFAULTS
    cfg = write(tmp_path / "c.yaml", SHORT)
    (tmp_path / "afile").write_text("not a folder\n")
    _plottable(tmp_path / "e" / "r000")
    args = {
        "run": ["run", cfg, "--executor", "serial"],
        "simulate": ["simulate", cfg],
        "plot": ["plot", "e"],
        "plot-compare": ["plot", "e", "--compare", "e"],
    }[command]
    if out is None:
        (tmp_path / default[command]).write_text("not a folder\n")
        check(tmp_path, args, [f"--out {default[command]}"])
    else:
        check(tmp_path, args + ["--out", out], [f"--out {out}", "afile"])


# ---------------------------------------------------------------- nothing written before the input is known to be good


@pytest.mark.parametrize("damage", ["unreadable-same-size", "absent-unlisted"])
@pytest.mark.parametrize("command", ["plot", "plot-out", "plot-compare"])
def test_plot_reads_every_series_before_it_writes(tmp_path, damage, command):
    good, bad = tmp_path / "good", tmp_path / "bad"
    _plottable(good / "r000")
    size = (good / "r000" / "series.npz").stat().st_size
    _plottable(bad / "r000", b"x" * size, listed=damage != "absent-unlisted")
    args = {
        "plot": ["plot", bad],
        "plot-out": ["plot", bad, "--out", "figs"],
        "plot-compare": ["plot", good, "--compare", bad],
    }[command]
    check(tmp_path, args, ["series.npz", "bad"])


def test_table_consistency_without_rows_and_of_a_damaged_series(tmp_path):
    """An experiment without rows (its line is named by the experiment) gets its consistency
    note, not a TypeError; a damaged series.npz is one line naming it."""
    _plottable(tmp_path / "good" / "r000")
    res = CliRunner().invoke(cli.app, ["table", str(tmp_path / "good"), "--consistency"])
    assert res.exit_code == 0 and "Left out" in res.stdout, (res.stderr, res.exception)
    size = (tmp_path / "good" / "r000" / "series.npz").stat().st_size
    _plottable(tmp_path / "bad" / "r000", b"x" * size)
    check(tmp_path, ["table", "bad", "--consistency"], ["series.npz", "unreadable"])


# ---------------------------------------------------------------- keys the run does not use are validated all the same


@pytest.mark.parametrize(
    "extra,key",
    [
        ("fusion: {federated_betas: [1.0]}\n", "fusion.federated_betas"),  # two sensors under paper_exact
        (
            "sensors: [bd]\nfusion: {federated_betas: [0.3, 0.7]}\n",
            "fusion.federated_betas",
        ),  # one filter (the two-share default [0.5, 0.5] is what every dumped config holds: accepted, listed unused)
        ("sensors: [dvl]\nbeidou: {latency_s: 500.0}\n", "beidou.latency_s"),  # beyond the run, Beidou unused
        ("sensors: [bd]\ndvl: {latency_s: 50.0}\n", "dvl.latency_s"),  # beyond the latency buffer, the DVL unused
        ("bdfix: {interval_s: 1.0e-300}\n", "bdfix.interval_s"),  # the fix unused
    ],
)
def test_keys_the_run_does_not_use_are_validated_all_the_same(tmp_path, extra, key):
    cfg = write(tmp_path / "u.yaml", None, short_text(extra).encode())
    for command in COMMANDS:
        check(tmp_path, [command[0], cfg, *command[1:]], ["u.yaml", key])


def test_validate_says_which_configured_keys_no_run_uses(tmp_path):
    extra = "sensors: [bd]\nfilter: {ukf_alpha: 0.5}\nfusion: {federated_betas: [1.0], latency_buffer_s: 5.0}\n"
    cfg = write(tmp_path / "u.yaml", None, short_text(extra).encode())
    res = CliRunner().invoke(cli.app, ["validate", str(cfg)])
    assert res.exit_code == 0, res.stderr
    [line] = [ln for ln in res.stdout.splitlines() if ln.startswith("# unused")]
    for key in (
        "dvl (sensors is ['bd'])",
        "filter.ukf_alpha (filter.kind is ckf)",
        "fusion.federated_betas (fusion.rule runs as single)",
        "fusion.latency_buffer_s",
    ):
        assert key in line, (key, line)
    res = CliRunner().invoke(cli.app, ["validate", str(PAPER_BASE)])
    assert res.exit_code == 0 and "# unused" not in res.stdout  # the paper's config uses every key it sets


# ---------------------------------------------------------------- every refusal names its file


def test_two_rows_or_files_of_one_folder_name_their_files(tmp_path):
    rows = write(tmp_path / "rows.yaml", None, short_text("rows:\n- {name: SINS/BD}\n- {name: sins bd}\n").encode())
    check(tmp_path, ["run", rows, "--executor", "serial", "--out", "runs"], ["rows.yaml", "'SINS/BD'", "'sins bd'"])
    a, b = write(tmp_path / "a.yaml", SHORT), write(tmp_path / "b.yaml", {**SHORT, "seed": 5})
    check(tmp_path, ["run", a, b, "--executor", "serial", "--out", "runs"], ["a.yaml", "b.yaml"])
