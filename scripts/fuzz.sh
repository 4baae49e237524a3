#!/usr/bin/env bash
# A long fuzz run of one of Kiln's loaders: scripts/fuzz.sh TARGET MINUTES
#
# TARGET is scene, material, gltf, image, wgsl, user_shader or all. The run uses the test
# suite's build of kiln-fuzz (debug assertions and overflow checks on, which is what a fuzzer
# wants) with the per-input memory limit at 1 GiB. When an input aborts the process (an
# allocation past the limit) or hangs past 10 s, the input is kept under target/fuzz/crashes/
# and the run goes on with the next seed until MINUTES are up. Panicking inputs are kept there
# too; shrink one with `target/debug/kiln-fuzz TARGET --minimise FILE --out FILE`, fix the
# loader, and add the small input to tests/fuzz/regressions/TARGET/.
set -uo pipefail
target=${1:?usage: scripts/fuzz.sh TARGET MINUTES}
minutes=${2:?usage: scripts/fuzz.sh TARGET MINUTES}
cd "$(dirname "$0")/.."
# KILN_FUZZ_BIN runs a copy made earlier, so that rebuilding the tree does not change a long run.
bin=${KILN_FUZZ_BIN:-target/debug/kiln-fuzz}
[ -n "${KILN_FUZZ_BIN:-}" ] || cargo build --quiet --bin kiln-fuzz || exit 2
seed=${SEED:-1}
end=$(( $(date +%s) + $(awk -v m="$minutes" 'BEGIN { print int(m * 60) }') ))
mkdir -p target/fuzz
log=target/fuzz/$target-$(date +%Y%m%d-%H%M%S).log
found=0
while :; do
    left=$(( end - $(date +%s) ))
    [ "$left" -gt 0 ] || break
    work=target/fuzz/work-$target-$seed
    "$bin" "$target" --seconds "$left" --seed "$seed" --work-dir "$work" --crash-dir target/fuzz/crashes | tee -a "$log"
    rc=${PIPESTATUS[0]}
    case $rc in
        0) ;;
        1) found=1 ;;
        3) found=1; echo "seed $seed: a hang (input kept under target/fuzz/crashes)" | tee -a "$log" ;;
        *)
            found=1
            for cur in "$work"/*/current.kfz; do
                [ -f "$cur" ] || continue
                name=$(basename "$(dirname "$cur")")
                mkdir -p "target/fuzz/crashes/$name"
                cp "$cur" "target/fuzz/crashes/$name/abort-seed$seed.kfz"
                echo "seed $seed: the process aborted (exit $rc); input kept as target/fuzz/crashes/$name/abort-seed$seed.kfz" | tee -a "$log"
            done
            ;;
    esac
    rm -rf "$work"
    seed=$(( seed + 1 ))
done
echo "log: $log"
exit $found
