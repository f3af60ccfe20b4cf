# Sourced by the checks that need a PyPI package (.ci/checks/dynamixel-sdk.sh, pinocchio.sh).
# `python_venv DIR PACKAGE VERSION MODULE` makes DIR a virtual environment holding PACKAGE at
# exactly VERSION (importable as MODULE), installing python3 with venv from Debian when missing,
# and rebuilding DIR when the installed version differs. It fails, never skips, when the
# package cannot be installed.
python_venv() {
  local venv=$1 package=$2 version=$3 module=$4
  if ! command -v python3 >/dev/null 2>&1 || ! python3 -c "import venv, ensurepip" >/dev/null 2>&1; then
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq --no-install-recommends python3 python3-venv ca-certificates
  fi
  if ! "$venv/bin/python" -c "import $module, importlib.metadata as m; \
      assert m.version('$package') == '$version'" >/dev/null 2>&1; then
    rm -rf "$venv"
    python3 -m venv "$venv"
    "$venv/bin/python" -m pip install --quiet --disable-pip-version-check "$package==$version"
  fi
  echo "$package $version in $venv"
}
