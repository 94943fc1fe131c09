#!/usr/bin/env bash
# Hostile and broken input through the real `btf` program (issues 18 and 19), one case per
# ctest (bad_input:<case>). Every bad input must give exit 2 and one line on stderr naming
# the file (file:line where there is one) or the option, within a second, with bounded
# memory (an address-space limit), never "internal error", and leave its folder usable.
#   bad_input_test.sh BTF CASE
set -euo pipefail
BTF=$1
CASE=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
fail() { echo "FAIL [$CASE]: $*" >&2; exit 1; }
# "Within a second" of the program's own start-up (which alone takes seconds on a loaded
# 2-core machine, and varies): the bound is twice a bare `btf --version` plus BAD_INPUT_MAX_S.
t0=$(date +%s.%N)
"$BTF" --version >/dev/null
t1=$(date +%s.%N)
MAX_S=$(awk -v a="$t0" -v b="$t1" -v m="${BAD_INPUT_MAX_S:-1}" 'BEGIN { print 2 * (b - a) + m }')
MEM=$((4 << 30))  # address space: far below what the table's inputs used to grab
# The memory bound: the address space, or under AddressSanitizer (which reserves terabytes of
# shadow address space; scripts/sanitize.sh sets BTF_SANITIZED) its own limits on one
# allocation and on the resident size, at the same 4 GiB.
if [ -n "${BTF_SANITIZED:-}" ]; then
    limit=(env "ASAN_OPTIONS=${ASAN_OPTIONS:-}:max_allocation_size_mb=4096:hard_rss_limit_mb=4096")
else
    limit=(prlimit --as=$MEM)
fi

# expect_bad WHERE CMD...: exit 2, one stderr line containing WHERE, no "internal error".
expect_bad() {
    local where=$1
    shift
    local start end rc
    start=$(date +%s.%N)
    set +e
    timeout 20 "${limit[@]}" "$@" >out.txt 2>err.txt </dev/null
    rc=$?
    set -e
    end=$(date +%s.%N)
    if grep -q "internal error" out.txt err.txt; then fail "internal error: $(cat err.txt)"; fi
    [ "$rc" -eq 2 ] || fail "exit $rc (want 2) from $*: $(tail -3 err.txt)"
    local lines
    lines=$(grep -c . err.txt || true)
    [ "$lines" -eq 1 ] || fail "$lines lines on stderr (want 1): $(cat err.txt)"
    grep -qF -- "$where" err.txt || fail "message does not name '$where': $(cat err.txt)"
    awk -v s="$start" -v e="$end" -v m="$MAX_S" 'BEGIN { exit !(e - s <= m) }' ||
        fail "took $(awk -v s="$start" -v e="$end" 'BEGIN { print e - s }') s (at most $MAX_S): $*"
    echo "ok: $(cat err.txt)"
}

# The built-in arm4 rig as a file, with `sed` expressions applied.
rig_file() {
    cat >rig.yaml <<'RIG'
name: arm4
kinematics: arm4
camera_azimuth_deg: 0
min_separation_deg: 6
settle_s: 0.25
exposure_s: 0.1
axes:
  turntable:     {min: -360, max: 360, max_rate_deg_per_min: 3600, accel_deg_per_s2: 90, home: min, controller: main, letter: X, steps_per_deg: 80}
  camera_tilt:   {min: 0, max: 80, max_rate_deg_per_min: 1200, accel_deg_per_s2: 40, home: min, controller: main, letter: Y, steps_per_deg: 80}
  light_azimuth: {min: 0, max: 360, max_rate_deg_per_min: 2400, accel_deg_per_s2: 60, home: min, controller: main, letter: Z, steps_per_deg: 80}
  light_tilt:    {min: 0, max: 85, max_rate_deg_per_min: 1200, accel_deg_per_s2: 40, home: min, controller: main, letter: A, steps_per_deg: 80}
controllers:
  main: {address: /dev/ttyUSB0, baud: 115200, trigger: coolant, trigger_pulse_s: 0.05, homing: true, soft_limits: true, hard_limits: false, homing_pulloff_deg: 1, homing_seek_deg_per_min: 600, homing_feed_deg_per_min: 60}
RIG
    local e
    for e in "$@"; do sed -i -e "$e" rig.yaml; done
}

small_sampling() {
    cat >small.yaml <<'S'
name: small
views: [{theta_deg: 0, count: 1}, {theta_deg: 40, count: 2}]
lights: [{theta_deg: 30, count: 2}]
S
}

# A small render-only dataset in folder $1.
small_dataset() {
    small_sampling
    "$BTF" -q capture --no-rig --sampling small.yaml --size 8 --spp 1 -o "$1" >/dev/null
}

# The journal line for the given fields, with a valid line checksum (FNV-1a 64).
journal_line() {
    python3 - "$1" <<'PY'
import sys
body = sys.argv[1]
h = 0xcbf29ce484222325
for c in body.encode():
    h = ((h ^ c) * 0x100000001b3) & 0xFFFFFFFFFFFFFFFF
print(f"{body}\tline=fnv1a64:{h:016x}")
PY
}

case $CASE in
rig_limits_1e300)
    rig_file 's/min: -360, max: 360/min: -1e300, max: 1e300/'
    expect_bad "rig.yaml:8: key 'axes.turntable.min'" "$BTF" plan --rig rig.yaml --sampling bonn-81 -o s.yaml
    ;;
rig_accel_1e-300)
    rig_file 's/accel_deg_per_s2: 90/accel_deg_per_s2: 1e-300/'
    expect_bad "rig.yaml:8: key 'axes.turntable.accel_deg_per_s2'" "$BTF" plan --rig rig.yaml --sampling tensortextures-777 -o s.yaml
    ;;
rig_limits_1e5)
    rig_file 's/min: -360, max: 360/min: -1e5, max: 1e5/'
    expect_bad "rig.yaml:8: key 'axes.turntable.min'" "$BTF" plan --rig rig.yaml --sampling tensortextures-777 -o s.yaml
    ;;
rig_range_three_turns)
    rig_file 's/min: -360, max: 360/min: -540, max: 540/'
    expect_bad "rig.yaml:8: key 'axes.turntable.max'" "$BTF" plan --rig rig.yaml --sampling tensortextures-777 -o s.yaml
    ;;
rig_settle_1e300)
    rig_file 's/settle_s: 0.25/settle_s: 1e300/'
    expect_bad "rig.yaml:5: key 'settle_s'" "$BTF" plan --rig rig.yaml --sampling tensortextures-777 -o s.yaml
    ;;
yaml_value_is_a_list)
    rig_file 's/settle_s: 0.25/settle_s: [0.25, 1]/'
    expect_bad "rig.yaml:5: key 'settle_s'" "$BTF" plan --rig rig.yaml --sampling tensortextures-777 -o s.yaml
    ;;
yaml_value_is_a_mapping)
    rig_file 's/letter: Y/letter: {a: 1}/'
    expect_bad "rig.yaml:9: key 'axes.camera_tilt.letter'" "$BTF" plan --rig rig.yaml --sampling tensortextures-777 -o s.yaml
    ;;
yaml_key_is_a_list)
    rig_file 's/^settle_s: 0.25/[settle_s, x]: 0.25/'
    expect_bad "rig.yaml:5" "$BTF" plan --rig rig.yaml --sampling tensortextures-777 -o s.yaml
    ;;
yaml_key_is_a_mapping)
    small_sampling
    printf '? {theta_deg: 1}\n: 3\n' >>small.yaml
    expect_bad "small.yaml:4" "$BTF" plan --sampling small.yaml -o s.yaml
    ;;
yaml_duplicate_key)
    rig_file 's/^exposure_s: 0.1/exposure_s: 0.1\nsettle_s: 3/'
    expect_bad "rig.yaml:7: key 'settle_s' given twice (first at line 5)" "$BTF" plan --rig rig.yaml --sampling tensortextures-777 -o s.yaml
    ;;
yaml_duplicate_nested_key)
    rig_file 's/letter: Y, steps_per_deg: 80/letter: Y, steps_per_deg: 80, letter: Z/'
    expect_bad "key 'axes.camera_tilt.letter' given twice" "$BTF" plan --rig rig.yaml --sampling tensortextures-777 -o s.yaml
    ;;
sampling_count_1e9)
    printf 'views: [{theta_deg: 30, count: 1000000000}]\nlights: [{theta_deg: 45, count: 4}]\n' >ring.yaml
    expect_bad "ring.yaml:1: key 'views[0].count'" "$BTF" plan --sampling ring.yaml -o s.yaml
    mkdir keep
    expect_bad "ring.yaml:1: key 'views[0].count'" "$BTF" capture --no-rig --sampling ring.yaml -o keep/ds
    [ ! -e keep/ds ] || fail "a folder was left"
    ;;
sampling_too_many_pairs_to_plan)
    printf 'views: [{theta_deg: 30, count: 200}]\nlights: [{theta_deg: 45, count: 200}]\n' >ring.yaml
    expect_bad "sampling 'ring'" "$BTF" -q plan --sampling ring.yaml -o s.yaml
    ;;
dataset_image_size_huge)
    small_dataset ds
    sed -i 's/^image: .*/image: {width: 2147483647, height: 2147483647, channels: 3}/' ds/dataset.yaml
    expect_bad "ds/dataset.yaml:5: key 'image.width'" "$BTF" fit ds -o m.ttex
    expect_bad "ds/dataset.yaml:5: key 'image.width'" "$BTF" dataset export ds -o x.npy
    ;;
heightmap_header_60000)
    python3 - <<'PY'
import struct, zlib
def chunk(kind, data):
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", 60000, 60000, 8, 0, 0, 0, 0))
png += chunk(b"IDAT", zlib.compress(b"\0" * 64)) + chunk(b"IEND", b"")
open("big.png", "wb").write(png)
PY
    expect_bad "big.png: image size 60000 x 60000 x 1 is larger" "$BTF" render --surface heightmap:file=big.png --view 30,0 --light 45,90 -o r.exr
    ;;
view_1e308)
    expect_bad "--view" "$BTF" render --surface coins --view 30,1e308 --light 45,0 -o r.exr
    ;;
fault_line_1e300)
    expect_bad "fault" "$BTF" rig simulate --fault alarm:line=1e300
    expect_bad "fault" "$BTF" rig simulate --fault stall:line=3,seconds=nan
    ;;
camera_attempts_0)
    small_sampling
    expect_bad "--camera-attempts" "$BTF" capture --no-rig --sampling small.yaml --size 8 --spp 1 --camera-attempts 0 -o ds
    [ ! -e ds ] || fail "a folder was left: $(ls -A ds)"
    "$BTF" -q capture --no-rig --sampling small.yaml --size 8 --spp 1 -o ds >/dev/null || fail "a new run after the bad one"
    # A folder left by an earlier run is replaced only when asked, saying what goes.
    expect_bad "already holds a capture" "$BTF" capture --no-rig --sampling small.yaml --size 8 --spp 1 -o ds
    "$BTF" capture --no-rig --sampling small.yaml --size 8 --spp 1 --replace -o ds >out.txt 2>err.txt ||
        fail "--replace: $(cat err.txt)"
    grep -q "removing the capture in ds (6 image files, 6 journaled samples" err.txt || fail "--replace says: $(cat err.txt)"
    "$BTF" -q dataset verify ds | grep -q "intact and complete" || fail "replaced dataset"
    echo "keep me" >ds/notes.txt
    expect_bad "--replace: ds holds 'notes.txt'" "$BTF" capture --no-rig --sampling small.yaml --size 8 --spp 1 --replace -o ds
    [ -e ds/dataset.yaml ] || fail "the refused --replace removed something"
    ;;
import_unreadable_image)
    small_dataset ds
    mkdir src
    i=0
    for f in ds/images/*.exr; do
        cp "$f" "src/s_tl030_pl$((i * 90))_tv040_pv000.exr"
        i=$((i + 1))
        [ $i -lt 4 ] || break
    done
    printf 'not an image' >src/s_tl030_pl270_tv040_pv000.exr
    expect_bad "src/s_tl030_pl270_tv040_pv000.exr" "$BTF" dataset import src imp
    [ ! -e imp ] || fail "a half-written import was left: $(ls -A imp)"
    rm src/s_tl030_pl270_tv040_pv000.exr
    "$BTF" -q dataset import src imp >/dev/null || fail "the retry"
    "$BTF" -q dataset verify imp >/dev/null || fail "verify of the retry"
    ;;
journal_angle_95)
    small_dataset ds
    journal_line "$(printf 'sample\tview=1\tlight=0\tstatus=missing\tview_theta=95\tview_phi=0\tlight_theta=30\tlight_phi=0\tfile=\tchecksum=\treason=x')" >>ds/journal.log
    n=$(wc -l <ds/journal.log)
    expect_bad "ds/journal.log:$n: view_theta=95 is outside [0, 90]" "$BTF" capture --resume ds
    ;;
journal_angle_1e300)
    small_dataset ds
    journal_line "$(printf 'sample\tview=1\tlight=0\tstatus=missing\tview_theta=30\tview_phi=1e300\tlight_theta=30\tlight_phi=0\tfile=\tchecksum=\treason=x')" >>ds/journal.log
    n=$(wc -l <ds/journal.log)
    expect_bad "ds/journal.log:$n: view_phi=1e300 is outside" "$BTF" capture --resume ds
    ;;
journal_light_theta_nan)
    small_dataset ds
    journal_line "$(printf 'sample\tview=1\tlight=0\tstatus=missing\tview_theta=30\tview_phi=0\tlight_theta=nan\tlight_phi=0\tfile=\tchecksum=\treason=x')" >>ds/journal.log
    n=$(wc -l <ds/journal.log)
    expect_bad "ds/journal.log:$n: light_theta=nan" "$BTF" capture --resume ds
    ;;
journal_two_pairs_one_file)
    small_dataset ds
    line=$(grep -m1 "view=0	light=0" ds/journal.log)
    sum=$(sed 's/.*checksum=\([^\t]*\).*/\1/' <<<"$line")
    journal_line "$(printf 'sample\tview=1\tlight=1\tstatus=captured\tview_theta=40\tview_phi=180\tlight_theta=30\tlight_phi=180\tfile=images/v000_l000.exr\tchecksum=%s\treason=' "$sum")" >>ds/journal.log
    n=$(wc -l <ds/journal.log)
    expect_bad "ds/journal.log:$n: file 'images/v000_l000.exr' of view 1 light 1 is also the file of view 0 light 0" "$BTF" capture --resume ds
    ;;
manifest_two_pairs_one_file)
    small_dataset ds
    sed -i 's/images\/v001_l001.exr/images\/v000_l000.exr/' ds/dataset.yaml
    expect_bad "is also the file of entries[0]" "$BTF" dataset verify ds
    ;;
manifest_angle_1e300)
    small_dataset ds
    sed -i '0,/phi: 0}/s//phi: 1e300}/' ds/dataset.yaml
    expect_bad "ds/dataset.yaml:" "$BTF" dataset info ds
    grep -q "outside \[-360, 360\]" err.txt || fail "$(cat err.txt)"
    ;;
stale_temporaries)
    small_dataset ds
    # A pid that is certainly gone: a child that has exited.
    sh -c 'exit 0' &
    dead=$!
    wait $dead
    echo partial >"ds/.dataset.tmp-$dead-0.yaml"
    echo partial >"ds/images/.v000_l000.tmp-$dead-3.exr"
    echo live >"ds/.dataset.tmp-$$-0.yaml"          # this shell is alive: never removed
    echo mine >ds/.notes.tmp-x.yaml                   # not a btfkit temporary name
    out=$("$BTF" -q dataset verify ds)
    grep -q "stale temporary .*: .dataset.tmp-$dead-0.yaml" <<<"$out" || fail "verify: $out"
    grep -q "stale temporary .*: images/.v000_l000.tmp-$dead-3.exr" <<<"$out" || fail "verify: $out"
    grep -q "tmp-$$-0" <<<"$out" && fail "verify lists a live writer's temporary: $out"
    "$BTF" -q capture --resume ds >/dev/null || fail "resume"
    [ ! -e "ds/.dataset.tmp-$dead-0.yaml" ] || fail "the manifest temporary stayed"
    [ ! -e "ds/images/.v000_l000.tmp-$dead-3.exr" ] || fail "the image temporary stayed"
    [ -e "ds/.dataset.tmp-$$-0.yaml" ] || fail "a live writer's temporary was removed"
    [ -e ds/.notes.tmp-x.yaml ] || fail "a file that is not btfkit's was removed"
    # A fit killed while writing its model: the next fit into that folder removes the rest.
    mkdir -p models
    echo partial >"models/.m.tmp-$dead-0.ttex"
    echo live >"models/.m.tmp-$$-1.ttex"
    "$BTF" -q fit ds --ranks 2,2 -o models/m.ttex >/dev/null || fail "fit"
    [ ! -e "models/.m.tmp-$dead-0.ttex" ] || fail "a killed fit's temporary stayed"
    [ -e "models/.m.tmp-$$-1.ttex" ] || fail "a live writer's model temporary was removed"
    ;;
pipeline_killed_in_heldout)
    small_sampling
    # What a run killed while creating heldout/ leaves: images/, the write test's
    # temporary and a manifest temporary, but no manifest yet.
    mkdir -p run/heldout/images
    echo x >"run/heldout/..write-test.tmp-$$-0"
    echo x >"run/heldout/.dataset.tmp-$$-1.yaml"
    echo x >"run/.report.tmp-999999999-0.html"
    "$BTF" -q pipeline --no-rig --sampling small.yaml --size 8 --spp 1 --frames 2 --sweep 1 \
        --completion-fits 1 -o run >out.txt 2>err.txt || fail "rerun: $(cat err.txt)"
    grep -q "internal error" err.txt && fail "$(cat err.txt)"
    [ -e run/heldout/dataset.yaml ] || fail "no heldout dataset"
    "$BTF" -q dataset verify run/heldout >/dev/null || fail "verify heldout"
    [ ! -e run/.report.tmp-999999999-0.html ] || fail "a stale temporary stayed in the run folder"
    # A folder that is not btfkit's is still refused.
    rm -rf run/heldout && mkdir -p run/heldout && echo mine >run/heldout/notes.txt
    # (the stages before it run first: no time bound here)
    set +e
    "$BTF" -q pipeline --no-rig --sampling small.yaml --size 8 --spp 1 --frames 2 --sweep 1 \
        --completion-fits 1 -o run >out.txt 2>err.txt
    rc=$?
    set -e
    [ "$rc" -eq 2 ] || fail "exit $rc: $(cat err.txt)"
    grep -q "run/heldout: exists and is not a dataset folder" err.txt || fail "$(cat err.txt)"
    [ -e run/heldout/notes.txt ] || fail "the user's file was removed"
    ;;
*)
    fail "no such case"
    ;;
esac
