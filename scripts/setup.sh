#!/usr/bin/env bash
# Idempotent setup for flexbody on Debian 12 (bookworm).
#   1. installs the Debian FEniCSx stack when a module is missing (as root;
#      otherwise prints the exact apt-get line and stops),
#   2. creates .venv from Debian's python with --system-site-packages,
#   2b. installs OpenBLAS (libopenblas0-serial) as the BLAS/LAPACK when missing
#      (as root; otherwise prints a note: the reference BLAS works, only slower),
#   3. installs the project editable with its test tools, never upgrading
#      Debian's numpy (its compiled modules are built against numpy 1.24), and
#      numba where pip finds a wheel (optional: the step loop falls back to numpy), and
#      pyNastran 1.4.1 (the nastran extra: NASTRAN decks; its tests always run).
# Used by the Makefile, .ci/run and docker/Dockerfile alike.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="${FLEXBODY_VENV:-$ROOT/.venv}"
PY=/usr/bin/python3
OPENBLAS_PACKAGE=libopenblas0-serial
APT_PACKAGES=(python3-dolfinx-real python3-petsc4py-real python3-slepc4py-real
  python3-gmsh python3-h5py python3-meshio python3-scipy python3-matplotlib
  python3-venv python3-pip "$OPENBLAS_PACKAGE")

have_modules() {
  [ -x "$PY" ] && "$PY" - <<'PY' >/dev/null 2>&1
import dolfinx, petsc4py, slepc4py, gmsh, h5py, meshio, scipy, matplotlib, venv
PY
}

# OpenBLAS (single-threaded) replaces Debian's reference BLAS/LAPACK through the
# alternatives system for numpy, PETSc and MUMPS alike: the factorization is 4.5-5x
# and the whole preprocess 1.5-1.7x faster (docs/performance.md, "BLAS").
have_openblas() {
  dpkg-query -W -f='${Status}' "$OPENBLAS_PACKAGE" 2>/dev/null | grep -q "install ok installed"
}

if ! have_modules; then
  if [ "$(id -u)" -ne 0 ]; then
    echo "flexbody setup: Debian packages are missing. Run as root:" >&2
    echo "  apt-get update && apt-get install -y --no-install-recommends ${APT_PACKAGES[*]}" >&2
    exit 1
  fi
  echo "flexbody setup: installing Debian packages (${APT_PACKAGES[*]})"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${APT_PACKAGES[@]}"
  have_modules || { echo "flexbody setup: Debian packages installed but dolfinx still does not import" >&2; exit 1; }
fi

if ! have_openblas; then
  if [ "$(id -u)" -eq 0 ]; then
    echo "flexbody setup: installing $OPENBLAS_PACKAGE (fast BLAS/LAPACK for numpy, PETSc, MUMPS)"
    export DEBIAN_FRONTEND=noninteractive
    apt-get install -y -qq --no-install-recommends "$OPENBLAS_PACKAGE" \
      || { apt-get update -qq && apt-get install -y -qq --no-install-recommends "$OPENBLAS_PACKAGE"; }
  else
    echo "flexbody setup: note: $OPENBLAS_PACKAGE is not installed; the reference BLAS works but" \
      "the preprocess is 1.5-1.7x slower (as root: apt-get install $OPENBLAS_PACKAGE)" >&2
  fi
fi

# FLEXBODY_SETUP_STAGE=system: the Debian packages only (the Docker image's first layer,
# so that a failure in the pip steps below does not repeat the apt step).
if [ "${FLEXBODY_SETUP_STAGE:-all}" = "system" ]; then
  echo "flexbody setup: Debian packages in place (stage system)"
  exit 0
fi

if [ ! -x "$VENV/bin/python" ] || ! "$VENV/bin/python" -c "import dolfinx" >/dev/null 2>&1; then
  echo "flexbody setup: creating $VENV (system site packages)"
  rm -rf "$VENV"
  "$PY" -m venv --system-site-packages "$VENV"
fi

# Constrain numpy (and friends) to the Debian versions so pip never replaces them.
CONSTRAINTS="$VENV/debian-constraints.txt"
"$VENV/bin/python" - > "$CONSTRAINTS" <<'PY'
import importlib.metadata as md
for name in ("numpy", "scipy", "h5py", "matplotlib"):
    try:
        print(f"{name}=={md.version(name)}")
    except md.PackageNotFoundError:
        pass
PY

STAMP="$VENV/.flexbody-installed"
# setup.py and the C source of the step loops (flexbody/dynamics/_compiled_loops.c) are
# compiled by the editable install: a change to either reinstalls too
if [ ! -f "$STAMP" ] || [ "$ROOT/pyproject.toml" -nt "$STAMP" ] || [ "$ROOT/setup.py" -nt "$STAMP" ] \
  || [ "$ROOT/flexbody/dynamics/_compiled_loops.c" -nt "$STAMP" ]; then
  # Debian ships numpy/scipy/h5py/matplotlib under distribution names pip does not
  # recognise (e.g. h5py._debian_h5py_serial), so installing the project's declared
  # dependencies would pull PyPI wheels built against another HDF5/numpy.  Install
  # the project itself without dependencies, then only the test tools.
  echo "flexbody setup: pip install --no-deps -e . ; pip install pytest ruff import-linter hypothesis pyNastran"
  "$VENV/bin/python" -m pip uninstall -q -y h5py >/dev/null 2>&1 || true
  "$VENV/bin/python" -m pip install -q --disable-pip-version-check --no-deps -e "$ROOT"
  # FLEXBODY_TEST_TOOLS=0 (the Docker image): no test tools where the tests do not go
  if [ "${FLEXBODY_TEST_TOOLS:-1}" != "0" ]; then
    "$VENV/bin/python" -m pip install -q --disable-pip-version-check \
      -c "$CONSTRAINTS" "pytest>=7" "ruff>=0.4" "import-linter>=2.0" "hypothesis>=6"
  fi
  # NASTRAN decks (the extra flexbody[nastran]): installed so that the deck tests run
  "$VENV/bin/python" -m pip install -q --disable-pip-version-check -c "$CONSTRAINTS" "pyNastran==1.4.1"
  "$VENV/bin/python" -m pip install -q --disable-pip-version-check -c "$CONSTRAINTS" "numba>=0.57" || echo "flexbody setup: numba not installed (optional: the prescribed-motion loop runs on numpy)" >&2
  touch "$STAMP"
fi
(cd / && "$VENV/bin/python" -c "import flexbody.dynamics._compiled_loops") >/dev/null 2>&1 \
  || echo "flexbody setup: note: the C step loop was not built (no C compiler or Python headers:" \
    "apt-get install gcc python3-dev, then rerun); runs fall back to numba or numpy, slower to start" >&2
"$VENV/bin/python" -c "import numpy, h5py, dolfinx; assert h5py.__file__.startswith('/usr/lib'), h5py.__file__; print(f'flexbody setup: ok (numpy {numpy.__version__}, dolfinx {dolfinx.__version__})')"
