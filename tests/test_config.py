"""Config loading: one-line errors naming file, key and problem; paths; canonical section hashes."""

from __future__ import annotations

from pathlib import Path

import pytest

from graspflow.errors import ConfigError
from stages.registry import load as load_config


@pytest.fixture
def tsv(tmp_path) -> Path:
    path = tmp_path / "rec.tsv"
    path.write_text("placeholder")
    return path


BAD_CONFIGS = [
    (
        "ingest:\n  sources:\n    - kind: qualisys_tsv\n      pth: rec.tsv\n",
        r"ingest\.sources\[0\]\.pth: unknown key 'pth' \(hint: did you mean 'path'\?\)",
    ),
    ("ingest:\n  sorces: []\n", r"ingest\.sorces: unknown key 'sorces' \(hint: did you mean 'sources'\?\)"),
    ("reprot: {}\n", r"reprot: unknown key 'reprot' \(hint: did you mean 'report'\?\)"),
    ("report:\n  sections: [the_fifth_paper]\n", r"report\.sections\[0\]: .*'eigenspaces'"),
    ("simulate:\n  frictoin: 0.5\n", r"simulate\.frictoin: unknown key 'frictoin' \(hint: did you mean 'friction'\?\)"),
    ("taxonomy:\n  windw: closing\n", r"taxonomy\.windw: unknown key 'windw' \(hint: did you mean 'window'\?\)"),
    ("decompose:\n  methods: [pca, lda]\n", r"decompose\.methods\[1\]: .*'pca'"),
    ("ingest:\n  sources:\n    - kind: c4d\n      path: rec.tsv\n", r"ingest\.sources\[0\]: .*'c4d'.*'c3d'"),
    (
        "ingest:\n  sources:\n    - kind: qualisys_tsv\n      path: rec.tsv\n      session: two\n",
        r"ingest\.sources\[0\]\.session: .*integer.*got 'two'",
    ),
    (
        "ingest:\n  sources:\n    - kind: qualisys_tsv\n      path: rec.tsv\n      units: inch\n",
        r"ingest\.sources\[0\]\.units: .*'auto', 'mm' or 'm'",
    ),
    ("ingest:\n  sources: []\n", r"ingest\.sources: .*at least 1"),
    (
        "ingest:\n  sources:\n    - kind: qualisys_tsv\n",
        r"ingest\.sources\[0\]\.path: required key is missing",
    ),
    ("ingest: [1, 2\n", r"line \d+: not valid YAML"),
    ("- a\n- b\n", r"top level must be a mapping"),
    ("seed: -1\n", r"seed: .*greater than or equal to 0"),
    (
        "ingest:\n  sources:\n    - kind: csv_markers\n      path: rec.tsv\n      units: mm\n      rate_hz: 100\n",
        r"ingest\.sources\[0\]: give exactly one of 'columns'",
    ),
    (
        "ingest:\n  sources:\n    - kind: qualisys_tsv\n      path: rec.tsv\n"
        "      segmentation: {kind: fixed, interval_s: -12}\n",
        r"ingest\.sources\[0\]\.segmentation\.interval_s: .*greater than 0",
    ),
    (
        "ingest:\n  sources: []\nseed: 1\ningest:\n  sources: []\n",
        r"line 4: key 'ingest' is given twice \(first on line 1\)",
    ),
    ("ingest: " + "[" * 100 + "]" * 100 + "\n", r"line 1: nested more than 64 levels deep"),
    (
        "a: &a [x, x, x, x, x, x, x, x, x, x]\n"
        + "".join(f"{c}: &{c} [{', '.join([f'*{p}'] * 10)}]\n" for p, c in zip("abcd", "bcde", strict=True)),
        r"expands to more than 100,000 values",
    ),
    ("simulate:\n  objects: [cuboid, teapot]\n", r"simulate: unknown object 'teapot' \(known: cuboid, "),
    (
        "simulate:\n  objects: [mine]\n  custom: {mine: {shape: box, size: [0.02, -0.01, 0.03], mass: 0.1}}\n",
        r"simulate: object mine: sizes and mass must be positive finite numbers",
    ),
    ("simulate:\n  sweeps: {objects: [teapot]}\n", r"simulate: unknown object 'teapot'"),
]


@pytest.mark.parametrize(("text", "message"), BAD_CONFIGS)
def test_bad_config_gives_one_line_naming_file_and_key(tmp_path, tsv, text, message):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError) as info:
        load_config(path)
    line = info.value.one_line()
    assert "\n" not in line
    assert line.startswith(f"{path}: ")
    assert __import__("re").search(message, line), line


def test_a_missing_input_file_is_the_runner_s_one_line_before_any_stage_runs(tmp_path, runner):
    """Config loading checks types and shapes; whether a file is there is checked through the stages' declared
    inputs, before the first stage runs (a file a lab stage of the same run will write is not missing)."""
    from stages.main import app

    path = tmp_path / "c.yaml"
    path.write_text(
        f"run_dir: {tmp_path / 'run'}\ningest:\n  sources:\n    - kind: qualisys_tsv\n      path: nothere.tsv\n"
    )
    assert load_config(path).ingest.sources[0].path == tmp_path / "nothere.tsv"
    result = runner.invoke(app, ["run", str(path)])
    assert result.exit_code == 2
    line = result.output.strip()
    assert "\n" not in line and line.endswith("nothere.tsv: not found (an input of the ingest stage)"), line
    assert not (tmp_path / "run").exists()


def test_missing_config_file(tmp_path):
    with pytest.raises(ConfigError, match=r"missing\.yaml: config file not found"):
        load_config(tmp_path / "missing.yaml")


def test_relative_paths_resolve_against_the_config_folder_and_env_vars_expand(tmp_path, monkeypatch):
    (tmp_path / "data").mkdir()
    (tmp_path / "data" / "rec.tsv").write_text("x")
    (tmp_path / "conf").mkdir()
    monkeypatch.setenv("MY_DATA", str(tmp_path / "data"))
    path = tmp_path / "conf" / "c.yaml"
    path.write_text(
        "ingest:\n  sources:\n"
        "    - {kind: qualisys_tsv, path: ../data/rec.tsv}\n"
        "    - {kind: qualisys_tsv, path: $MY_DATA/rec.tsv, name: second}\n"
    )
    config = load_config(path, cwd=tmp_path)
    assert [s.path for s in config.ingest.sources] == [tmp_path / "data" / "rec.tsv"] * 2
    assert config.run_dir == tmp_path / "runs" / "c"


def test_section_hash_ignores_layout_and_defaults_but_not_values(tmp_path, tsv):
    a = tmp_path / "a.yaml"
    b = tmp_path / "b.yaml"
    c = tmp_path / "c.yaml"
    a.write_text("ingest:\n  sources:\n    - {kind: qualisys_tsv, path: rec.tsv, session: 1}\n")
    b.write_text("# same thing, other layout\ningest:\n  sources:\n    - path: rec.tsv\n      kind: qualisys_tsv\n")
    c.write_text("ingest:\n  sources:\n    - {kind: qualisys_tsv, path: rec.tsv, session: 2}\n")
    ha, hb, hc = (load_config(p).section_sha256("ingest") for p in (a, b, c))
    assert ha == hb
    assert ha != hc


# Settings that several sections carry, and the sections (as JSON-schema definitions) that carry them: each must
# have one default everywhere.
SHARED_SETTINGS = {
    "executor": ["FitConfig", "SimulateConfig"],
    "hands": ["MapConfig", "SimulateConfig"],
    "menagerie_root": ["MapConfig", "SimulateConfig"],
    "models": ["MapConfig", "SimulateConfig"],
    "exclude_labels": ["MapConfig", "PostureSelection", "KeypointPostures", "TaxonomyConfig"],
    "frames_per_movement": ["PostureSelection", "KeypointPostures", "TaxonomyConfig"],
    "joints": ["PostureSelection", "KeypointPostures", "TaxonomyConfig"],
    "sources": ["PostureSelection", "KeypointPostures", "TaxonomyConfig"],
    "per_subject": ["PostureSelection", "KeypointPostures", "TaxonomyConfig"],
}


def test_each_shared_setting_has_one_default_in_the_json_schema():
    import json

    from graspflow.sim.pull import PullSettings
    from graspflow.sim.scene import CLEARANCE_M
    from stages.registry import Config

    schema = Config.model_json_schema()
    definitions = schema["$defs"]
    for setting, owners in SHARED_SETTINGS.items():
        defaults = set()
        for owner in owners:
            spec = definitions[owner]["properties"][setting]
            assert "default" in spec, f"{owner}.{setting} has no default"
            defaults.add(json.dumps(spec["default"], sort_keys=True))
        assert len(defaults) == 1, f"{setting}: defaults {sorted(defaults)} in {owners}"
    # The trial's constants: the config's defaults are the library's.
    pull = definitions["PullOptions"]["properties"]
    assert pull["rate_n_per_s"]["default"] == PullSettings.rate_n_per_s
    assert pull["max_force_n"]["default"] == PullSettings.max_force_n
    assert definitions["SimulateConfig"]["properties"]["clearance_m"]["default"] == CLEARANCE_M


def test_map_and_simulate_reject_the_same_hand_lists():
    from graspflow.map.config import MapConfig
    from graspflow.sim.config import SimulateConfig

    for model in (MapConfig, SimulateConfig):
        for hands, message in (([], "name at least one hand"), (["shadow", "r2d2"], "unknown hand 'r2d2'")):
            with pytest.raises(ValueError, match=message):
                model(hands=hands)
