"""Where things lie inside our FMUs, for the code that builds them and the code that runs them: the binaries
folder of each FMI version and the name of the binding library beside the loader (docs/binding.md)."""

#: The binaries folder by FMI version: FMI 2.0's platform name and FMI 3.0's platform tuple (64-bit Linux).
PLATFORMS = {2: "linux64", 3: "x86_64-linux"}


def binding_name(name: str) -> str:
    """File name of the binding library beside the FMU's loader binaries/<platform>/<name>.so.

    Parameters
    ----------
    name : str
        The FMU's model identifier.

    Returns
    -------
    str
    """
    return f"{name}.binding.so"
