"""Build the C test FMUs of tests/fmus/ (NAME.c and NAME.xml): compiled with the system C compiler against
fmpy's FMI headers and zipped with their model description.

`python tests/c_fmus.py simple_vehicle tests/fmus` builds tests/fmus/simple_vehicle.fmu by hand (docs/system-files.md).
"""
import subprocess
import zipfile
from pathlib import Path

import fmpy

SOURCES = Path(__file__).parent / "fmus"


def build_c_fmu(name, out_dir, model_description=None):
    """Compile tests/fmus/NAME.c into out_dir/NAME.fmu (model_description: replacement XML text); its path."""
    out_dir = Path(out_dir)
    library = out_dir / f"{name}.so"
    command = ["cc", "-shared", "-fPIC", "-O2", f"-I{Path(fmpy.__file__).parent / 'c-code'}",
               str(SOURCES / f"{name}.c"), "-o", str(library), "-lm"]
    result = subprocess.run(command, capture_output=True, text=True)
    assert result.returncode == 0, f"compiling {name} failed:\n{result.stderr}"
    fmu = out_dir / f"{name}.fmu"
    with zipfile.ZipFile(fmu, "w") as archive:
        archive.writestr("modelDescription.xml", model_description or (SOURCES / f"{name}.xml").read_text())
        archive.write(library, f"binaries/linux64/{name}.so")
    return fmu


if __name__ == "__main__":  # python tests/c_fmus.py NAME OUT_DIR: e.g. simple_vehicle tests/fmus
    import sys

    print(f"wrote {build_c_fmu(sys.argv[1], sys.argv[2])}")
