#!/usr/bin/env bash
# The Python environment of the FMPy test (crates/fmu/tests/fmpy.rs, docs/fmu.md#the-test):
# a venv in target/fmpy-venv (or $FMPY_VENV) with FMPy from PyPI. Idempotent: does nothing
# when the venv already holds exactly these packages. Safe to run beside other apt-get
# installs (it waits for the dpkg lock).
#
# Fast on purpose (docs/fmu.md#the-test has the measured times):
# - FMPy and only the modules that its validation, FMU3Slave and simulate_fmu import, pinned
#   and installed with --no-deps: pip resolves nothing, and FMPy's other requirements (cmake,
#   a 31 MB wheel, for compiling FMUs from source; nbformat with jsonschema, for notebooks;
#   jinja2 and msgpack, for its templates and remoting) are not fetched. A module missing here
#   fails the test; nothing is stubbed.
# - --no-compile: no .pyc for the whole of numpy; Python compiles what the test imports.
# - With a pip for python3 already installed (Debian's python3-pip, pyenv), the venv is made
#   without pip and filled by that pip (--python), which skips ensurepip.
# - apt-get (only when python3 or its venv module is missing; scripts/lib/apt.sh) refreshes
#   its lists only when the package is unknown.
set -euo pipefail
cd "$(dirname "$0")/../.."
venv=${FMPY_VENV:-target/fmpy-venv}
packages="fmpy==0.3.32 numpy==2.4.6 lxml==6.2.1 attrs==26.1.0 lark==1.3.1"
stamp="$venv/urt-dobc-packages"
t0=$SECONDS

if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$packages" ] &&
    "$venv/bin/python" -c "import fmpy" 2>/dev/null; then
    echo "fmpy setup: $venv already has $packages"
    exit 0
fi

. scripts/lib/apt.sh
command -v python3 >/dev/null || apt_install "fmpy setup" python3 python3-venv >/dev/null
rm -rf "$venv"
mkdir -p "$(dirname "$venv")"
pip_args=(install --quiet --disable-pip-version-check --no-deps --no-compile $packages)
if python3 -m pip --version >/dev/null 2>&1 && python3 -m venv --without-pip "$venv" 2>/dev/null &&
    python3 -m pip --python "$venv/bin/python" "${pip_args[@]}"; then
    how="python3's pip"
else
    rm -rf "$venv"
    # Debian's python3 has no ensurepip without python3-venv.
    python3 -m venv "$venv" 2>/dev/null || { rm -rf "$venv"; apt_install "fmpy setup" python3-venv >/dev/null; python3 -m venv "$venv"; }
    "$venv/bin/python" -m pip "${pip_args[@]}"
    how="the venv's pip"
fi
"$venv/bin/python" -c "import fmpy.validation, fmpy.fmi3, fmpy.simulation"
echo "$packages" >"$stamp"
echo "fmpy setup: $packages in $venv with $how, $((SECONDS - t0)) s"
