"""The comparison of the designs: error sampling and metrics, division checks, ratios and
outputs, the command without synthesis."""

import json

import pytest

from fxshade.model import DatapathConfig
from fxshade.sim.synthesis.compare import (compute_ratios, division_check, division_verdict,
                                           error_metrics, error_sampling, write_outputs)
from fxshade.sim.synthesis.designs import DESIGNS, build_design, lyon_config

SMALL = dict(cos_frac=6, n_bits=4, internal_frac=8, out_frac=6)


def test_lyon_config():
    config = DatapathConfig()
    for squarings in (3, 5):
        lyon = lyon_config(config, squarings)
        assert lyon.squarings == squarings and lyon.t.fmt == lyon.t_full_format
        assert lyon.cos == config.cos and lyon.out == config.out


def test_error_sampling_and_metrics():
    config = DatapathConfig.from_widths(**SMALL)
    cos, n = error_sampling(config.cos, config.n)
    assert cos[0] == 0 and cos[-1] == config.cos.one and len(n) == 16
    big_cos, _ = error_sampling(DatapathConfig().cos, DatapathConfig().n)
    assert len(big_cos) == 4097
    metrics = {name: error_metrics(build_design(name, config)) for name in DESIGNS}
    assert metrics["multiplier"] is None
    # The exact pow is far closer to Blinn than the lobe approximations.
    assert metrics["pow"]["max_abs_err"] < metrics["lobe"]["max_abs_err"]
    assert metrics["schlick"]["max_impl_err_lsb"] <= 0.5 + 1e-9


def test_division_checks(tmp_path):
    config = DatapathConfig.from_widths(**SMALL)
    rows = {}
    for name in ("lobe", "schlick", "pow"):
        design = build_design(name, config)
        row = {"design": name, **division_check(design, tmp_path / name, lambda _: None)}
        if name == "schlick":
            row["quotient_bits"] = design.config.quotient_bits
        rows[name] = row
    assert rows["lobe"]["division_cells"] == 0 and rows["lobe"]["divider_modules"] == 0
    assert rows["schlick"]["divider_modules"] == 1
    assert rows["schlick"]["divider_stages"] == rows["schlick"]["quotient_bits"]
    assert division_verdict(rows["lobe"]) and division_verdict(rows["schlick"])
    assert division_verdict(rows["pow"]) is None
    assert not division_verdict({**rows["lobe"], "division_cells": 1})


def test_ratios_and_outputs(tmp_path):
    rows = [
        {"design": "lobe", "description": "x", "fmax_mhz": 300.0, "logic_plus_ffs": 100,
         "dsps": 5, "division_cells": 0, "divider_modules": 0, "division_ok": True,
         "notes": []},
        {"design": "schlick", "description": "y", "fmax_mhz": 200.0, "logic_plus_ffs": 350,
         "dsps": 1, "division_ok": True, "notes": ["a note"]},
        {"design": "pow", "description": "z", "dsps": 18, "max_abs_err": 1e-5,
         "notes": []},
        {"design": "multiplier", "description": "w", "fmax_mhz": 142.0, "notes": []},
    ]
    ratios = compute_ratios(rows)
    assert ratios["lobe_fmax_over_lone_multiplier"]["value"] == pytest.approx(300 / 142)
    assert ratios["schlick_logic_ffs_over_lobe"]["value"] == pytest.approx(3.5)
    assert ratios["pow_dsps_over_lobe"]["value"] == pytest.approx(3.6)
    meta = {"device": "dev", "config_summary": "cfg", "error_sampling": "grid"}
    write_outputs(rows, ratios, meta, tmp_path)
    for suffix in ("csv", "json", "md", "png"):
        assert (tmp_path / f"compare.{suffix}").stat().st_size > 0
    markdown = (tmp_path / "compare.md").read_text()
    assert "met" in markdown and "a note" in markdown
    assert json.loads((tmp_path / "compare.json").read_text())["rows"][0]["design"] == "lobe"


SMALL_FLAGS = ["--cos-frac", "6", "--n-bits", "4", "--internal-frac", "8", "--out-frac", "6"]


def test_compare_command_without_synthesis(capsys, tmp_path):
    from fxshade.sim.cli import main
    assert main(["compare", *SMALL_FLAGS, "--no-synth", "--designs", "lobe", "schlick",
                 "-o", str(tmp_path)]) == 0
    data = json.loads((tmp_path / "compare.json").read_text())
    rows = {row["design"]: row for row in data["rows"]}
    assert rows["lobe"]["division_ok"] and rows["schlick"]["division_ok"]
    assert "Division checks: lobe pass, schlick pass" in capsys.readouterr().out
    assert main(["compare", *SMALL_FLAGS, "--norm", "seed", "--no-synth", "-o",
                 str(tmp_path)]) == 2


def _moved_rows():
    return [
        {"design": "lobe", "description": "x", "device": "LFE5U-25F-6 CABGA256",
         "larger_device": False, "max_err_lsb": 2.0e4, "logic_plus_ffs": 700, "dsps": 17,
         "fmax_mhz": 69.0, "notes": []},
        {"design": "pow", "description": "z", "device": "LFE5U-85F-6 CABGA381",
         "larger_device": True, "max_err_lsb": 1.9, "logic_plus_ffs": 2800, "dsps": 67,
         "fmax_mhz": 56.0, "notes": ["67 DSPs exceed LFE5U-25F-6 CABGA256"]},
        {"design": "multiplier", "description": "w", "device": "LFE5U-25F-6 CABGA256",
         "larger_device": False, "logic_plus_ffs": 72, "dsps": 1, "fmax_mhz": 142.0,
         "notes": []},
    ]


def test_a_design_on_a_larger_device_is_marked_in_table_and_chart(tmp_path):
    from fxshade.sim.synthesis.compare import PLOT_PANELS, plot_figure
    rows = _moved_rows()
    meta = {"device": "LFE5U-25F-6 CABGA256", "config_summary": "cfg", "error_sampling": "g"}
    write_outputs(rows, compute_ratios(rows), meta, tmp_path)
    markdown = (tmp_path / "compare.md").read_text()
    assert "| **LFE5U-85F-6 CABGA381** (larger device) | yes |" in markdown
    assert "Placed on a larger device, because they do not fit LFE5U-25F-6 CABGA256: pow " \
           "(on LFE5U-85F-6 CABGA381)" in markdown
    csv_lines = (tmp_path / "compare.csv").read_text().splitlines()
    header = csv_lines[0].split(",")
    assert [line.split(",")[header.index("larger_device")] for line in csv_lines[1:]] == \
        ["no", "yes", "no"]
    png = (tmp_path / "compare.png").read_bytes()
    assert b"Software" not in png[:4096]
    write_outputs(rows, compute_ratios(rows), meta, tmp_path / "again")
    assert (tmp_path / "again" / "compare.png").read_bytes() == png

    figure = plot_figure(rows, meta)
    assert "placed on LFE5U-85F-6 CABGA381" in figure._suptitle.get_text()
    for axis, (_, _, label, _, on_device) in zip(figure.axes, PLOT_PANELS):
        assert axis.get_ylabel() == label and "(" in label  # every axis states its unit
        hatches = [patch.get_hatch() for patch in axis.patches]
        assert hatches == ([None, "xx", None] if on_device else [None, None, None])
        texts = [text.get_text() for text in axis.texts]
        assert ("on LFE5U-85F-6" in texts) == on_device
    # The multiplier has no model, so no error: said, not drawn as a zero.
    assert "not measured" in [text.get_text() for text in figure.axes[0].texts]


def test_compare_command_marks_a_design_moved_to_a_larger_device(capsys, tmp_path,
                                                                 monkeypatch):
    """The command's own fallback (synthesis replaced by a stand-in that reports too many
    DSP blocks for the first device, as a real run of pow on the LFE5U-25F does)."""
    import fxshade.sim.cli.compare as command
    from fxshade.sim.cli import main
    from fxshade.sim.synthesis.synth import SynthResult
    devices = []

    def synthesize(verilog, top, device, workdir, **kwargs):
        devices.append(device.describe())
        placed = len(devices) > 1
        return SynthResult(top=top, target="ecp5", device=device.describe(), luts=10,
                           carry=2, ffs=5, dsps=40, logic=14, cells={}, other={},
                           fmax_mhz=100.0 if placed else None,
                           notes=[] if placed else ["not placed"])
    monkeypatch.setattr(command, "synthesize", synthesize)
    assert main(["compare", *SMALL_FLAGS, "--designs", "lobe", "-o", str(tmp_path)]) == 0
    assert devices == ["LFE5U-25F-6 CABGA256", "LFE5U-85F-6 CABGA381"]
    row = json.loads((tmp_path / "compare.json").read_text())["rows"][0]
    assert row["larger_device"] is True and row["device"] == "LFE5U-85F-6 CABGA381"
    out = capsys.readouterr().out
    assert "**LFE5U-85F-6 CABGA381** (larger device)" in out
    assert "Placed on a larger device, because they do not fit LFE5U-25F-6 CABGA256: lobe" \
        in out
