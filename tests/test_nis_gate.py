"""The outlier gate (fusion.nis_gate_probability, nis_gate_max_rejections; docs/filters.md): a
sample whose NIS is beyond the chi-square quantile is not applied, unless the sensor's last
max_rejections samples were not; unset, it leaves every number and the run's identity alone."""

import yaml

from helpers import PAPER_BASE, SMALL_ERRORS, scored
from navbench import config, store
from navbench.pipeline import batch_file, execute, runs
from navbench.recordings import recording

OUTLIERS = (20, 21, 22)  # fix rows 2 km north of the truth
GATE = "fusion.nis_gate_probability=0.9999"


def _score(cfg, *overrides):
    exp = batch_file.load(cfg, ["sensors=[bdfix]", *SMALL_ERRORS, *overrides])[0].exp
    return scored(exp, 0, *execute.run_inputs(exp, 0)) | {"updates": _updates(exp)}


def _updates(exp):
    from navbench.fusion.runner import run_experiment
    from navbench.scoring import series

    r = run_experiment(exp, 0, *execute.run_inputs(exp, 0))
    return series.mean_nis(exp, r, 0.0)["nis_updates_bdfix"]


def _outliers(folder):
    table = recording.read_csv(folder / "bdfix.csv")
    data, j = table.data.copy(), table.columns.index("lat_rad")
    for k in OUTLIERS:
        data[k, j] += 2000.0 / 6.37e6
        data[k, table.columns.index("lat_deg")] = float(data[k, j]) * 180.0 / 3.141592653589793
    store.write_csv(folder / "bdfix.csv", table.columns, data)


def test_the_gate_refuses_outliers_and_opens_after_max_rejections(small):
    folder, cfg = small
    clean, clean_gated = _score(cfg), _score(cfg, GATE)
    assert clean_gated == clean and clean["updates"] == 60  # the fixes at 1..60 s; none beyond the 0.9999 quantile
    _outliers(folder)
    taken, gated = _score(cfg), _score(cfg, GATE)
    opened = _score(cfg, GATE, "fusion.nis_gate_max_rejections=1")
    assert taken["max_position_error_m"] > clean["max_position_error_m"] + 100.0, (clean, taken)
    assert gated["updates"] == 60 - len(OUTLIERS), gated
    assert abs(gated["max_position_error_m"] - clean["max_position_error_m"]) < 1.0, (clean, gated)
    # max_rejections 1: the second outlier in a row is applied (and the clean fixes after the jump are
    # refused in turn until the filter is back: measured 46 updates)
    assert (
        opened["max_position_error_m"] > gated["max_position_error_m"] + 100 and opened["updates"] != gated["updates"]
    )


def test_an_unset_gate_stays_out_of_the_dump_and_the_run_identity():
    base = config.load(PAPER_BASE)
    for key in ("nis_gate_probability", "nis_gate_max_rejections"):
        assert key not in yaml.safe_load(config.dump(base))["fusion"]
    assert runs.config_key(config.load(PAPER_BASE, ["fusion.nis_gate_max_rejections=3"])) == runs.config_key(base)
    gated = config.load(PAPER_BASE, [GATE])
    assert yaml.safe_load(config.dump(gated))["fusion"]["nis_gate_max_rejections"] == 5
    assert config.validate(yaml.safe_load(config.dump(gated)), "config.yaml") == gated
