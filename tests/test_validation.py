"""Configs refused before anything runs: the Beidou elevation mask (a check that needs the
trajectory) is checked by `navbench validate` and by `navbench run` while the batch is planned,
one line on stderr naming the file and the satellite, exit code 2."""

from helpers import PAPER_BASE, navbench, write_yaml

SHORT = {"extends": str(PAPER_BASE), "duration_s": 120.0, "metrics": {"eval_start_s": 0.0}}
MASKED = "beidou.elevation_mask_deg=80"  # the paper's GEOs and IGSOs are all lower


def _one_masked_line(proc, cfg):
    assert proc.returncode == 2, (proc.stdout, proc.stderr)
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith(f"error: {cfg}: beidou.satellites."), lines[0]
    assert "' is at elevation " in lines[0] and lines[0].endswith("below elevation_mask_deg (80)"), lines[0]
    return lines[0]


def test_validate_refuses_a_satellite_below_the_mask(tmp_path):
    cfg = write_yaml(tmp_path / "short.yaml", {**SHORT, "name": "short"})
    assert navbench("validate", cfg).returncode == 0
    line = _one_masked_line(navbench("validate", cfg, "--set", MASKED), cfg)
    assert line.startswith(f"error: {cfg}: beidou.satellites.0: satellite 'C03' ") and "at t = 0 s" in line


def test_validate_checks_every_row(tmp_path):
    cfg = write_yaml(
        tmp_path / "rows.yaml",
        {
            **SHORT,
            "name": "rows",
            "rows": [{"name": "good"}, {"name": "masked", "beidou": {"elevation_mask_deg": 80.0}}],
        },
    )
    _one_masked_line(navbench("validate", cfg), cfg)


def test_run_refuses_it_naming_the_file_before_any_run(tmp_path):
    good = write_yaml(tmp_path / "good.yaml", {**SHORT, "name": "good"})
    masked = write_yaml(tmp_path / "masked.yaml", {**SHORT, "name": "masked", "beidou": {"elevation_mask_deg": 80.0}})
    out = tmp_path / "runs"
    _one_masked_line(navbench("run", good, masked, "--executor", "serial", "--out", out), masked)
    assert not out.exists() or not any(out.iterdir())
    _one_masked_line(navbench("run", good, "--set", MASKED, "--executor", "serial", "--out", out), good)
    assert not out.exists() or not any(out.iterdir())
