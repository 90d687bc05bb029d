#!/usr/bin/env bash
# Sets up the Python side on a fresh Debian machine: the Debian packages of
# MuJoCo's offscreen rendering (EGL on Mesa), a virtual environment with numpy,
# mujoco, matplotlib (the plots and the examples' figures), pytest, hypothesis
# (the property tests of the argument conversions) and mypy (its stubtest
# checks the type stubs against the module), and the vservo bindings built by
# maturin from crates/vs-py (cargo's progress shown). Then
# checks that MuJoCo renders offscreen with MUJOCO_GL=egl.
#
#   scripts/setup-python.sh                 # venv in .venv
#   VSERVO_VENV=/path/venv scripts/setup-python.sh
#   scripts/setup-python.sh --with-toolbox  # + machinevision-toolbox-python (timing comparison)
#
# Needs: Python >= 3.11 with the venv module (PYTHON, default python3), the
# Rust toolchain (cargo), and apt for the Debian packages (as root, or through
# sudo when it is there).
set -euo pipefail
cd "$(dirname "$0")/.."

venv="${VSERVO_VENV:-.venv}"
python="${PYTHON:-python3}"
toolbox=0
for arg in "$@"; do
  case "$arg" in
    --with-toolbox) toolbox=1 ;;
    *) echo "usage: $0 [--with-toolbox]" >&2; exit 2 ;;
  esac
done

# MuJoCo's EGL backend: the GL vendor-neutral dispatch (libEGL, libOpenGL) and
# Mesa's EGL and DRI drivers (llvmpipe renders without a GPU).
debs=(libegl1 libopengl0 libegl-mesa0 libgl1-mesa-dri libgles2)
missing=()
for p in "${debs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ "${#missing[@]}" -gt 0 ]; then
  echo "== apt-get install ${missing[*]}"
  if [ "$(id -u)" -eq 0 ]; then sudo=(); elif command -v sudo >/dev/null; then sudo=(sudo); else
    echo "need root or sudo to install: ${missing[*]}" >&2; exit 1
  fi
  "${sudo[@]}" apt-get update -qq
  DEBIAN_FRONTEND=noninteractive "${sudo[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
else
  echo "== Debian packages present: ${debs[*]}"
fi

"$python" - <<'PY'
import sys
if sys.version_info < (3, 11):
    sys.exit(f"Python >= 3.11 is needed, this is {sys.version.split()[0]}")
PY

if [ ! -x "$venv/bin/python" ]; then
  echo "== venv $venv"
  "$python" -m venv "$venv"
fi
pip=("$venv/bin/python" -m pip --disable-pip-version-check -q)
echo "== pip: numpy mujoco matplotlib pytest hypothesis mypy"
"${pip[@]}" install "numpy>=1.24" "mujoco>=3.1" "matplotlib>=3.7" "pytest>=7" "hypothesis>=6" "mypy>=1.10"
if [ "$toolbox" -eq 1 ]; then
  echo "== pip: machinevision-toolbox-python"
  "${pip[@]}" install machinevision-toolbox-python
fi
# maturin builds the wheel itself (not through `pip install ./crates/vs-py`,
# which shows nothing while cargo compiles), so that cargo's progress is
# printed: the first release build of the workspace's crates takes a few
# minutes on 2 cores, a rebuild seconds.
echo "== maturin build --release (crates/vs-py; cargo prints its progress)"
"${pip[@]}" install "maturin>=1.7,<2"
wheels="$(mktemp -d)"
trap 'rm -rf "$wheels"' EXIT
"$venv/bin/maturin" build --release -m crates/vs-py/Cargo.toml -i "$venv/bin/python" --out "$wheels"
echo "== pip install the vservo wheel"
"${pip[@]}" install --force-reinstall --no-deps "$wheels"/vservo-*.whl

echo "== offscreen rendering check (MUJOCO_GL=egl)"
MUJOCO_GL=egl "$venv/bin/python" - <<'PY'
import mujoco, numpy as np, vservo
xml = """<mujoco><worldbody><light pos="0 0 2"/>
<geom type="plane" size="1 1 .1" rgba="1 1 1 1"/>
<geom type="sphere" size=".05" pos="0 0 .05" rgba="0 0 0 1"/>
<camera name="c" pos="0 0 1"/></worldbody></mujoco>"""
m = mujoco.MjModel.from_xml_string(xml)
d = mujoco.MjData(m)
mujoco.mj_forward(m, d)
with mujoco.Renderer(m, 48, 64) as r:
    r.update_scene(d, camera="c")
    img = r.render()
det = vservo.Detector(64, 48, dark=True)
dots = det.detect(img)
assert img.shape == (48, 64, 3) and len(dots) == 1, (img.shape, dots)
assert np.allclose(dots[0], [32.0, 24.0], atol=0.5), dots
print(f"mujoco {mujoco.__version__} renders offscreen with EGL; vservo {vservo.__version__} finds the dot at {dots[0].round(2)}")
PY
echo "== ready: $venv/bin/python (activate with: . $venv/bin/activate)"
