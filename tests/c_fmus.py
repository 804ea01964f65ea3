"""Build the C test FMUs of tests/c_fmu_sources/ (NAME.c and NAME.xml): compiled with the system C compiler against
the package's FMI 2.0 headers (fmus/native/fmi2/; an FMI 3.0 model description: its FMI 3.0 headers,
fmus/native/fmi3/) and zipped with their model description.

`python tests/c_fmus.py simple_vehicle tests/c_fmu_sources` builds tests/c_fmu_sources/simple_vehicle.fmu by hand
(docs/system-files.md).
"""
import subprocess
import zipfile
from pathlib import Path

SOURCES = Path(__file__).parent / "c_fmu_sources"
FMI2_HEADERS, FMI3_HEADERS = (Path(__file__).resolve().parent.parent / "fmus" / "native" / v for v in ("fmi2", "fmi3"))


def build_c_fmu(name, out_dir, model_description=None, source=None):
    """Compile tests/c_fmu_sources/NAME.c into out_dir/NAME.fmu (model_description: replacement XML text; source: the C
    file to compile instead); its path."""
    out_dir = Path(out_dir)
    library = out_dir / f"{name}.so"
    xml = model_description or (SOURCES / f"{name}.xml").read_text()
    fmi3 = 'fmiVersion="3.0"' in xml
    headers = FMI3_HEADERS if fmi3 else FMI2_HEADERS
    command = ["cc", "-shared", "-fPIC", "-O2", f"-I{headers}", str(source or SOURCES / f"{name}.c"), "-o",
               str(library), "-lm"]
    result = subprocess.run(command, capture_output=True, text=True)
    assert result.returncode == 0, f"compiling {name} failed:\n{result.stderr}"
    fmu = out_dir / f"{name}.fmu"
    with zipfile.ZipFile(fmu, "w") as archive:
        archive.writestr("modelDescription.xml", xml)
        archive.write(library, f"binaries/{'x86_64-linux' if fmi3 else 'linux64'}/{name}.so")
    return fmu


if __name__ == "__main__":  # python tests/c_fmus.py NAME OUT_DIR: e.g. simple_vehicle tests/c_fmu_sources
    import sys

    print(f"wrote {build_c_fmu(sys.argv[1], sys.argv[2])}")
