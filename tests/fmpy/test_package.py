"""What the tools look for in every FMU fmu_build packs (Touchdown.fmu, LanderBody.fmu and the
cross-check layout's variants): `fmpy validate` and `fmutool -check` clean, a real model.png
(a PNG that Pillow decodes, as the FMPy GUI does), the third-party licence notices that
cargo-about generated under documentation/licenses/, and a GUID of its own for each model
description. Run by tests/fmpy/run.sh."""

import io
import os
import pathlib
import subprocess
import sys
import zipfile

import pytest
from fmpy import read_model_description
from PIL import Image

ROOT = pathlib.Path(__file__).resolve().parents[2]
FMU = pathlib.Path(os.environ.get("TOUCHDOWN_FMU", ROOT / "target" / "fmu" / "Touchdown.fmu"))
OUT = FMU.parent
BIN = pathlib.Path(sys.executable).parent
CROSS = sorted((OUT / "crosscheck").glob("fmus/2.0/cs/linux64/Touchdown/*/*/*.fmu"))
FMUS = [FMU, OUT / "LanderBody.fmu"] + CROSS
LICENSES = "documentation/licenses/THIRD-PARTY-LICENSES.html"


def run(*args):
    return subprocess.run([str(a) for a in args], capture_output=True, text=True, timeout=600)


def test_the_layout_holds_three_models():
    assert len(CROSS) >= 3, CROSS


@pytest.mark.parametrize("fmu", FMUS, ids=lambda p: p.stem)
def test_fmpy_validate_and_fmutool_check_are_clean(fmu):
    r = run(BIN / "fmpy", "validate", fmu)
    assert r.returncode == 0 and "No problems found" in r.stdout, r.stdout + r.stderr
    r = run(BIN / "fmutool", "-input", fmu, "-check")
    out = r.stdout + r.stderr
    assert r.returncode == 0 and "compliant with FMI-2.0" in out and "No semantic error" in out, out
    assert "ERROR" not in out, out


@pytest.mark.parametrize("fmu", FMUS, ids=lambda p: p.stem)
def test_model_png_and_licence_notices(fmu):
    with zipfile.ZipFile(fmu) as z:
        png = z.read("model.png")
        notices = z.read(LICENSES).decode()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    im = Image.open(io.BytesIO(png))
    im.load()  # decodes every chunk: a truncated or corrupt file raises
    assert im.format == "PNG" and im.size == (256, 256)
    # Not a blank canvas: the bed and the pad are drawn.
    assert len(set(im.convert("RGB").getdata())) > 2
    # cargo-about's notices name the statically linked crates and carry licence texts.
    assert "nalgebra" in notices and "Apache License" in notices and "MIT" in notices


def test_each_model_description_has_its_own_guid():
    guids = {}
    for fmu in FMUS:
        g = read_model_description(str(fmu)).guid
        # The cross-check copy of the default scene is Touchdown.fmu itself.
        guids.setdefault(g, set()).add(fmu.read_bytes())
    assert all(len(v) == 1 for v in guids.values()), "two different FMUs share a GUID"
    assert len(guids) >= len(CROSS) + 1


@pytest.mark.parametrize("fmu", CROSS, ids=lambda p: p.stem)
def test_reference_csv_has_at_most_ten_variables(fmu):
    ref = fmu.parent / f"{fmu.stem}_ref.csv"
    header = ref.read_text().splitlines()[0].split(",")
    assert header[0] == '"time"' and 1 <= len(header) - 1 <= 10, header
