"""The FMI cross-check layout fmu_build writes under target/fmu/crosscheck: each model
directory passes fmpy's cross-check repository validation, and fmpy simulating its FMU with
its _in.csv and _ref.opt reproduces its _ref.csv (fmpy.util.validate_result). Run by
tests/fmpy/run.sh (pass this file), after `cargo run --release -p fmu_build`."""

import os
import pathlib

import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.cross_check.validate_vendor_repo import validate_test_fmu
from fmpy.util import read_csv, read_ref_opt_file, validate_result

ROOT = pathlib.Path(__file__).resolve().parents[2]
FMU = pathlib.Path(os.environ.get("TOUCHDOWN_FMU", ROOT / "target" / "fmu" / "Touchdown.fmu"))
BASE = FMU.parent / "crosscheck" / "fmus" / "2.0" / "cs" / "linux64" / "Touchdown"
MODELS = ("FootpadRegolith", "FootpadRegolithTiny", "CobwebLanderTiny")


def model_dirs():
    return sorted(BASE.glob("*/*")) if BASE.exists() else []


def test_layout_has_both_scenes():
    assert BASE.exists(), f"{BASE} missing: run `cargo run --release -p fmu_build`"
    versions = [p.name for p in BASE.iterdir()]
    assert len(versions) == 1, versions
    assert sorted(p.name for p in model_dirs()) == sorted(MODELS)
    for d in model_dirs():
        m = d.name
        for f in (f"{m}.fmu", f"{m}_in.csv", f"{m}_ref.csv", f"{m}_ref.opt", "ReadMe.txt"):
            assert (d / f).is_file(), d / f


@pytest.mark.parametrize("model", MODELS)
def test_fmpy_validates_the_model_directory(model):
    (d,) = [p for p in model_dirs() if p.name == model]
    assert validate_test_fmu(str(d)) == []


@pytest.mark.parametrize("model", MODELS)
def test_fmpy_reproduces_the_reference(model):
    (d,) = [p for p in model_dirs() if p.name == model]
    fmu = str(d / f"{model}.fmu")
    opt = read_ref_opt_file(str(d / f"{model}_ref.opt"))
    ref = read_csv(str(d / f"{model}_ref.csv"))
    inp = read_csv(str(d / f"{model}_in.csv"))
    md = read_model_description(fmu)
    # The scene is a parameter: apply its start value from this FMU's modelDescription.xml,
    # as importers that honour start values do (fmpy applies only the ones it is given).
    scene = next(v.start for v in md.modelVariables if v.name == "scene")
    res = simulate_fmu(
        fmu, start_time=opt["StartTime"], stop_time=opt["StopTime"],
        step_size=opt["StepSize"], output_interval=opt["StepSize"], input=inp,
        start_values={"scene": scene}, output=list(ref.dtype.names[1:]),
    )
    assert len(res) == len(ref), (len(res), len(ref))
    rel_out = validate_result(result=res, reference=ref, stop_time=opt["StopTime"])
    assert rel_out == 0, f"{model}: {rel_out:.1%} of samples outside the reference band"
    # The contact force really rises: the reference is not trivially zero.
    assert ref["contact.force.z"][-1] > 1.0
