"""System formats: read TOML, SSP and OSP files into a checked Plan; write SSP, OSP and a container FMU from one."""
from qauv.cosim.formats.container import write_container
from qauv.cosim.formats.loading import load_system
from qauv.cosim.formats.osp import read_osp, write_osp
from qauv.cosim.formats.ssp import read_ssp, write_ssp
from qauv.cosim.formats.system_file import read_toml

__all__ = ["load_system", "read_osp", "read_ssp", "read_toml", "write_container", "write_osp", "write_ssp"]
