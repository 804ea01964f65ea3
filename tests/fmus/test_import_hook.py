"""`import qauv` adds an import hook (the compiled copy's finder, fmus/packaging/compile.py) only when it uses the
compiled copy of the model code: none without one for these sources, none with QAUV_PURE_PYTHON=1."""
import os
import subprocess
import sys

CHECK = ("import sys, qauv, qauv.plant.dynamics as d\n"
         "print(sum(type(f).__name__ == '_CompiledModelFinder' for f in sys.meta_path), d.__file__.endswith('.py'))")


def hooks(env):
    """(finders of the compiled copy on sys.meta_path, whether qauv.plant.dynamics came from its .py) after
    `import qauv` in a fresh interpreter with the environment `env`."""
    out = subprocess.run([sys.executable, "-c", CHECK], env=env, capture_output=True, text=True, check=True).stdout
    count, from_source = out.split()
    return int(count), from_source == "True"


def test_no_hook_without_a_compiled_copy(tmp_path):
    env = {k: v for k, v in os.environ.items() if k != "QAUV_PURE_PYTHON"}
    assert hooks({**env, "XDG_CACHE_HOME": str(tmp_path)}) == (0, True)  # an empty cache: no compiled copy


def test_no_hook_with_pure_python_set():
    assert hooks({**os.environ, "QAUV_PURE_PYTHON": "1"}) == (0, True)
