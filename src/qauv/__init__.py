"""qauv: the quadrotor-like AUV of Cheng et al. (JMSE 2025) and its tracking controller as FMI 2.0 FMUs.

Subpackages: `qauv.plant` (the vehicle model), `qauv.controller` (the tracking
law), `qauv.ocean` (the ocean current), `qauv.fmus` (FMU packaging and build),
`qauv.cosim` (the co-simulation engine, system formats and the generic
commands), `qauv.studies` (the paper's application: scenario, validation,
sweeps, robustness, figures, the study commands); `qauv.cli` assembles the
`qauv` command. Importing qauv makes qauv.plant and qauv.controller load
their compiled copy where `qauv build` made one for these sources (see
`qauv.fmus.packaging.compile`).
"""
__version__ = "0.2.0"

from .fmus.packaging.compile import use_compiled_model

use_compiled_model()
