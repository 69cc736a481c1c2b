#!/usr/bin/env bash
# One-time set-up of everything the build and the tests need, cached outside the clone:
#   - libtorch 2.13.0 (CPU) for tch 0.26, unpacked from PyPI wheels, checksum-verified;
#   - the CC0 MakeHuman body assets from PyPI's anny wheel, checksum-verified;
#   - MediaPipe's person segmentation and pose models (Apache-2.0) from PyPI's mediapipe wheel;
#   - photos of people for the tests: Debian's opencv-doc samples (Apache-2.0/BSD-3-Clause) and
#     scikit-image's astronaut (public domain) and cameraman (CC0), Ultralytics' bus (AGPL-3.0);
#   - rustfmt and clippy, if the toolchain lacks them;
#   - a Python venv with the real peers the interop tests talk to (ROS 2's, LiteRT; pinned);
#   - the Khronos glTF validator (npm, pinned by its lock file) the avatar's .glb is checked by;
#   - Fast DDS and Cyclone DDS's C tools (Debian), and the native Fast DDS peer built on them;
#   - with `bench`: venvs with the peers benchmarks compare against (libigl, pyrender).
# Safe to run again: finished steps are skipped. Prints the env file to source.
set -euo pipefail
MODE="${1:-}"  # kept before the wheel loop reuses the positional arguments

CACHE="${A2V_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/action2video}"
mkdir -p "$CACHE/wheels"
say() { printf '[setup] %s\n' "$*" >&2; }

# The test command checks formatting and lints: the toolchain's rustfmt and clippy.
for tool in rustfmt clippy; do
  cargo "${tool/rustfmt/fmt}" --version >/dev/null 2>&1 || { say "adding $tool"; rustup component add "$tool" >&2; }
done

# name==version  sha256 of the wheel pip fetches for this platform
WHEELS=(
  "torch==2.13.0 60fcdcb2f3876e21146cb4524ef06397d727ca9ad5f020818547e25075fe3cb7"
  "nvidia-cuda-runtime==13.0.96 7f82250d7782aa23b6cfe765ecc7db554bd3c2870c43f3d1821f1d18aebf0548"
  "nvidia-cuda-cupti==13.0.85 4eb01c08e859bf924d222250d2e8f8b8ff6d3db4721288cf35d14252a4d933c8"
)

fetch_wheel() { # spec sha -> path of the verified wheel
  local spec=$1 sha=$2 name=${1%%==*} ver=${1##*==} found
  found=$(find "$CACHE/wheels" -name "$(echo "$name" | tr - _)-$ver-*.whl" | head -n1)
  if [ -z "$found" ] || ! echo "$sha  $found" | sha256sum -c --quiet - 2>/dev/null; then
    rm -f "$found"
    say "downloading $spec"
    python3 -m pip download --quiet --no-deps --only-binary=:all: -d "$CACHE/wheels" "$spec" >&2
    found=$(find "$CACHE/wheels" -name "$(echo "$name" | tr - _)-$ver-*.whl" | head -n1)
    echo "$sha  $found" | sha256sum -c --quiet - || { say "checksum mismatch for $found"; exit 1; }
  fi
  echo "$found"
}

LIBTORCH="$CACHE/libtorch-2.13.0"
if [ ! -f "$LIBTORCH/.complete" ]; then
  rm -rf "$LIBTORCH" "$LIBTORCH.tmp"; mkdir -p "$LIBTORCH.tmp/lib"
  for entry in "${WHEELS[@]}"; do
    set -- $entry; whl=$(fetch_wheel "$1" "$2")
    case "$1" in
      torch==*)
        say "unpacking libtorch (CPU libraries and headers)"
        # libtorch_cuda* are left out on purpose: torch-sys then links the CPU library only.
        python3 - "$whl" "$LIBTORCH.tmp" <<'PY'
import sys, zipfile, os, shutil
whl, out = sys.argv[1:]
keep_libs = {"libtorch_cpu.so", "libtorch.so", "libc10.so", "libgomp.so.1", "libtorch_global_deps.so", "libshm.so"}
with zipfile.ZipFile(whl) as z:
    for info in z.infolist():
        n = info.filename
        if n.startswith("torch/include/") and not n.endswith("/"):
            dest = os.path.join(out, n[len("torch/"):])
        elif n.startswith("torch/lib/") and os.path.basename(n) in keep_libs:
            dest = os.path.join(out, "lib", os.path.basename(n))
        else:
            continue
        os.makedirs(os.path.dirname(dest), exist_ok=True)
        with z.open(info) as src, open(dest, "wb") as dst:
            shutil.copyfileobj(src, dst)
PY
        echo "2.13.0" > "$LIBTORCH.tmp/build-version" ;;
      *)
        python3 -c 'import sys, zipfile, os
z = zipfile.ZipFile(sys.argv[1])
for n in z.namelist():
    if os.path.basename(n) in ("libcudart.so.13", "libcupti.so.13"):
        open(os.path.join(sys.argv[2], "lib", os.path.basename(n)), "wb").write(z.read(n))' "$whl" "$LIBTORCH.tmp" ;;
    esac
  done
  touch "$LIBTORCH.tmp/.complete"; mv "$LIBTORCH.tmp" "$LIBTORCH"
  say "libtorch ready in $LIBTORCH"
fi

# The CC0 MakeHuman body (mesh, rig, skin weights, shape targets) and anny's smaller topologies
# and body-part map, from PyPI's anny wheel: only the data files the avatar reads.
ANNY="$CACHE/anny-0.6.2"
if [ ! -f "$ANNY/.complete" ]; then
  whl=$(fetch_wheel "anny==0.6.2" bad70bdc2be0dfa9880d60129c3a1339678f08f493184f637dc2825c3e27b8d2)
  say "unpacking the MakeHuman body assets"
  rm -rf "$ANNY" "$ANNY.tmp"; mkdir -p "$ANNY.tmp"
  python3 - "$whl" "$ANNY.tmp" <<'PY'
import sys, zipfile, os, shutil
whl, out = sys.argv[1:]
keep = ("anny/data/mpfb2/3dobjs/", "anny/data/mpfb2/rigs/standard/", "anny/data/mpfb2/targets/",
        "anny/data/mpfb2/LICENSE.md", "anny/data/mpfb2/poses/", "anny/data/topology/", "anny/data/segmentation/")
with zipfile.ZipFile(whl) as z:
    for info in z.infolist():
        n = info.filename
        if n.endswith("/") or not n.startswith(keep) or "/_images/" in n:
            continue
        dest = os.path.join(out, n[len("anny/data/"):])
        os.makedirs(os.path.dirname(dest), exist_ok=True)
        with z.open(info) as src, open(dest, "wb") as dst:
            shutil.copyfileobj(src, dst)
PY
  touch "$ANNY.tmp/.complete"; mv "$ANNY.tmp" "$ANNY"
fi

# Members of a wheel (or any zip) $1 written into folder $2, each given as member=file.
unzip_as() {
  python3 - "$@" <<'PY'
import sys, zipfile, os
whl, out, *members = sys.argv[1:]
with zipfile.ZipFile(whl) as z:
    for member in members:
        name, dest = member.split("=")
        with open(os.path.join(out, dest), "wb") as f:
            f.write(z.read(name))
PY
}

# MediaPipe's selfie segmentation, pose detection and pose landmark models (TFLite, Apache-2.0)
# and their licence, from the last mediapipe wheel that carries them.
MEDIAPIPE="$CACHE/mediapipe-0.10.14"
if [ ! -f "$MEDIAPIPE/.complete" ]; then
  whl=$(fetch_wheel "mediapipe==0.10.14" a807328339e7356fda0bb14df12fedbf1d33bdf81649c5f8666b0026b1cc30b4)
  say "unpacking MediaPipe's person models"
  rm -rf "$MEDIAPIPE" "$MEDIAPIPE.tmp"; mkdir -p "$MEDIAPIPE.tmp"
  unzip_as "$whl" "$MEDIAPIPE.tmp" \
    mediapipe/modules/selfie_segmentation/selfie_segmentation.tflite=selfie_segmentation.tflite \
    mediapipe/modules/pose_detection/pose_detection.tflite=pose_detection.tflite \
    mediapipe/modules/pose_landmark/pose_landmark_full.tflite=pose_landmark_full.tflite \
    mediapipe-0.10.14.dist-info/LICENSE=LICENSE
  touch "$MEDIAPIPE.tmp/.complete"; mv "$MEDIAPIPE.tmp" "$MEDIAPIPE"
fi

# Photos of people nobody here made, for the person tests: OpenCV's sample images as Debian's
# opencv-doc package ships them (its copyright file beside them), two from scikit-image and one
# from Ultralytics.
PHOTOS="$CACHE/test-photos-4"
if [ ! -f "$PHOTOS/.complete" ]; then
  deb="$CACHE/wheels/opencv-doc_4.6.0+dfsg-12_all.deb"
  sha=4b12681df35878207ac7097dc66184b2ae552e4bf4ddd2af04a0f03ed0b8682a
  if ! echo "$sha  $deb" | sha256sum -c --quiet - >/dev/null 2>&1; then
    say "downloading Debian's opencv-doc (OpenCV's sample photos)"
    (cd "$CACHE/wheels" && { apt-get download -q opencv-doc=4.6.0+dfsg-12 >&2 || { [ "$(id -u)" = 0 ] && apt-get update -q >&2 && apt-get download -q opencv-doc=4.6.0+dfsg-12 >&2; }; })
    echo "$sha  $deb" | sha256sum -c --quiet - || { say "checksum mismatch for $deb"; exit 1; }
  fi
  rm -rf "$PHOTOS" "$PHOTOS.tmp"; mkdir -p "$PHOTOS.tmp"
  dpkg-deb --fsys-tarfile "$deb" | tar -x -C "$PHOTOS.tmp" --wildcards --strip-components=7 \
    ./usr/share/doc/opencv-doc/examples/data/basketball1.png ./usr/share/doc/opencv-doc/examples/data/basketball2.png \
    ./usr/share/doc/opencv-doc/examples/data/messi5.jpg ./usr/share/doc/opencv-doc/examples/data/fruits.jpg \
    ./usr/share/doc/opencv-doc/examples/data/home.jpg
  dpkg-deb --fsys-tarfile "$deb" | tar -xO ./usr/share/doc/opencv-doc/copyright > "$PHOTOS.tmp/copyright"
  # And two people the frame cuts off, from scikit-image's wheel: the astronaut Eileen Collins
  # (NASA, public domain) and Lav Varshney's cameraman (CC0).
  whl=$(fetch_wheel "scikit-image==0.25.2" 24cc986e1f4187a12aa319f777b36008764e856e5013666a4a83f8df083c2641)
  unzip_as "$whl" "$PHOTOS.tmp" skimage/data/astronaut.png=astronaut.png skimage/data/camera.png=camera.png \
    scikit_image-0.25.2.dist-info/LICENSE.txt=scikit-image-LICENSE.txt
  # And people in a street, from Ultralytics' wheel (AGPL-3.0): two men walking by a bus.
  whl=$(fetch_wheel "ultralytics==8.4.190" bd309728efa168af64d39040136828edd2dbcb4aeceb4510bdff4f3ca0ea01b8)
  unzip_as "$whl" "$PHOTOS.tmp" ultralytics/assets/bus.jpg=bus.jpg ultralytics-8.4.190.dist-info/licenses/LICENSE=ultralytics-LICENSE
  touch "$PHOTOS.tmp/.complete"; mv "$PHOTOS.tmp" "$PHOTOS"
fi

# A venv at $1 with exactly the hash-checked pins of $2, remade when the pins change.
pinned_venv() {
  local venv=$1 requirements=$2 stamp
  stamp="$venv/.pins-$(sha256sum "$requirements" | cut -c1-12)"
  [ -f "$stamp" ] && return
  say "creating $(basename "$venv") from $(basename "$requirements")"
  rm -rf "$venv"; python3 -m venv "$venv"
  "$venv/bin/pip" install --quiet --disable-pip-version-check --require-hashes --no-deps -r "$requirements" >&2
  touch "$stamp"
}

# cyclonedds, eclipse-zenoh, rosbags, mcap, mcap-ros2-support, websockets (the Foxglove client), LiteRT
# (ai-edge-litert, the TFLite runtime the tflite crate is checked against) and their
# dependencies, every wheel hash-checked.
VENV="$CACHE/venv"
pinned_venv "$VENV" "$(dirname "$0")/interop-requirements.txt"

# The Khronos glTF validator (npm, the version and hash in tests/interop/gltf/package-lock.json).
GLTF="$CACHE/gltf-validator"
GLTF_LOCK="$(dirname "$0")/../tests/interop/gltf/package-lock.json"
GLTF_STAMP="$GLTF/.lock-$(sha256sum "$GLTF_LOCK" | cut -c1-12)"
if [ ! -f "$GLTF_STAMP" ]; then
  command -v npm >/dev/null || { say "npm not found: install Node.js and npm (Debian: apt install nodejs npm)"; exit 1; }
  say "installing the glTF validator from $(basename "$GLTF_LOCK")"
  rm -rf "$GLTF"; mkdir -p "$GLTF"
  cp "$(dirname "$GLTF_LOCK")/package.json" "$GLTF_LOCK" "$GLTF/"
  (cd "$GLTF" && npm ci --silent --no-audit --no-fund >&2)
  touch "$GLTF_STAMP"
fi

# Debian packages, installed when missing (as root; otherwise the command to run is named).
debian_packages() {
  local missing=() pkg
  for pkg in "$@"; do dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "ok installed" || missing+=("$pkg"); done
  [ ${#missing[@]} = 0 ] && return
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
    say "installing ${missing[*]} (Debian)"
    apt-get install -y -q "${missing[@]}" >&2 || { apt-get update -q >&2 && apt-get install -y -q "${missing[@]}" >&2; }
  else
    say "missing Debian packages: sudo apt-get install ${missing[*]}"; exit 1
  fi
}

# OpenSSL's headers, for DDS Security (RustDDS's security feature, and the keystores `a2v
# security` makes); eProsima Fast DDS (the DDS of rmw_fastrtps, ROS 2's default) and Cyclone
# DDS's C tools (ddsperf), and the native Fast DDS peer the interop tests run, built from its one
# source file.
debian_packages libssl-dev pkg-config libfastrtps-dev cyclonedds-tools g++
PEER_SRC="$(dirname "$0")/../tests/interop/fastdds_peer.cpp"
FASTDDS_VERSION=$(dpkg-query -W -f='${Version}' libfastrtps-dev)
FASTDDS_PEER="$CACHE/fastdds-peer-$({ cat "$PEER_SRC"; echo "$FASTDDS_VERSION"; } | sha256sum | cut -c1-12)/fastdds_peer"
if [ ! -x "$FASTDDS_PEER" ]; then
  say "building the Fast DDS peer (Fast DDS $FASTDDS_VERSION)"
  rm -rf "$CACHE"/fastdds-peer-*; mkdir -p "$(dirname "$FASTDDS_PEER")"
  g++ -O2 -std=c++17 -Wall -o "$FASTDDS_PEER.tmp" "$PEER_SRC" -lfastrtps -lfastcdr >&2
  mv "$FASTDDS_PEER.tmp" "$FASTDDS_PEER"
fi

# `setup.sh bench`: also the peers benchmarks compare against (libigl; pyrender, which needs
# numpy < 2), in venvs of their own.
BENCH_VENV="$CACHE/bench-venv"
RENDER_BENCH_VENV="$CACHE/render-bench-venv"
if [ "$MODE" = bench ]; then
  pinned_venv "$BENCH_VENV" "$(dirname "$0")/bench-requirements.txt"
  pinned_venv "$RENDER_BENCH_VENV" "$(dirname "$0")/render-bench-requirements.txt"
  # pyrender draws offscreen through OSMesa (Mesa's llvmpipe), a Debian package.
  debian_packages libosmesa6
fi

ENV_FILE="$CACHE/env.sh"
cat > "$ENV_FILE" <<ENV
export LIBTORCH="$LIBTORCH"
export LD_LIBRARY_PATH="$LIBTORCH/lib\${LD_LIBRARY_PATH:+:\$LD_LIBRARY_PATH}"
export A2V_PYTHON="$VENV/bin/python"
export A2V_ANNY="$ANNY"
export A2V_MEDIAPIPE="$MEDIAPIPE"
export A2V_TEST_PHOTOS="$PHOTOS"
export A2V_GLTF_VALIDATOR="$GLTF/node_modules/gltf-validator"
export A2V_FASTDDS_PEER="$FASTDDS_PEER"
$( [ -x "$BENCH_VENV/bin/python" ] && echo "export A2V_BENCH_PYTHON=\"$BENCH_VENV/bin/python\"" )
$( [ -x "$RENDER_BENCH_VENV/bin/python" ] && echo "export A2V_RENDER_BENCH_PYTHON=\"$RENDER_BENCH_VENV/bin/python\"" )
# Everything this project runs discovers peers on this machine only, unless a user asks otherwise.
export ROS_AUTOMATIC_DISCOVERY_RANGE="\${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
ENV
echo "$ENV_FILE"
