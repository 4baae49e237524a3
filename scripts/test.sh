#!/usr/bin/env bash
# Installs what Kiln's tests need on a fresh Debian/Ubuntu machine, then runs every test.
# GPU tests run on whatever adapter wgpu finds; on a machine without a GPU that is Mesa's
# software Vulkan driver (lavapipe), which this script installs when it is missing, and the
# backend parity test also renders through GL on Mesa's llvmpipe (EGL), installed likewise.
set -euo pipefail
cd "$(dirname "$0")/.."

need=()
[ -e /usr/share/vulkan/icd.d/lvp_icd.x86_64.json ] || [ -e /usr/share/vulkan/icd.d/lvp_icd.json ] || need+=(mesa-vulkan-drivers)
command -v Xvfb >/dev/null 2>&1 || need+=(xvfb)
# Mesa's EGL and its software GL driver (llvmpipe), for the backend parity test on GL.
compgen -G '/usr/lib/*/libEGL.so.1' >/dev/null || need+=(libegl1)
[ -e /usr/share/glvnd/egl_vendor.d/50_mesa.json ] || need+=(libegl-mesa0)
compgen -G '/usr/lib/*/dri/swrast_dri.so' >/dev/null || need+=(libgl1-mesa-dri)
if [ ${#need[@]} -gt 0 ]; then
  echo "installing: ${need[*]}"
  SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${need[@]}" >/dev/null
fi

# Mesa prints a warning without a runtime dir, and its shader cache must not leak between runs.
if [ -z "${XDG_RUNTIME_DIR:-}" ] || [ ! -d "${XDG_RUNTIME_DIR}" ]; then
  export XDG_RUNTIME_DIR="$(mktemp -d)"
  chmod 700 "$XDG_RUNTIME_DIR"
fi
export MESA_SHADER_CACHE_DISABLE=true
# Without a real GPU, pin the software Vulkan driver so no other ICD answers.
if [ -z "${VK_DRIVER_FILES:-}" ] && ! ls /dev/dri/renderD* >/dev/null 2>&1 && ! command -v nvidia-smi >/dev/null 2>&1; then
  for icd in /usr/share/vulkan/icd.d/lvp_icd.x86_64.json /usr/share/vulkan/icd.d/lvp_icd.json; do
    [ -e "$icd" ] && export VK_DRIVER_FILES="$icd" && break
  done
fi

log="$(mktemp)"
status=0
cargo test --locked "$@" 2>&1 | tee "$log" || status=$?
# One closing line for the whole run, summed over every test binary.
awk '/^test result:/ { for (i = 1; i <= NF; i++) { if ($(i+1) ~ /^passed/) p += $i; if ($(i+1) ~ /^failed/) f += $i } }
     END { printf "tests: %d passed, %d failed\n", p, f }' "$log"
rm -f "$log"
exit "$status"
