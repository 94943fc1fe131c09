#!/usr/bin/env bash
# End-to-end test of `btf rig`: a simulated controller served by `btf rig simulate` on a pty
# and loopback TCP, driven by `btf rig status|home|goto|unlock|jog|watch|configure|console` as
# separate processes, the way an operator at the machine would.
set -euo pipefail
BTF=$1
work=$(mktemp -d)
link=$work/grbl
pids=()
cleanup() {
    for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; wait "$p" 2>/dev/null || true; done
    rm -rf "$work"
}
trap cleanup EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

"$BTF" -q rig simulate --pty-link "$link" --tcp 127.0.0.1:0 --time-scale 50 >"$work/sim.out" &
pids+=($!)
for _ in $(seq 100); do grep -q '^tcp ' "$work/sim.out" 2>/dev/null && break; sleep 0.05; done
tcp=$(sed -n 's/^tcp //p' "$work/sim.out")
[ -L "$link" ] || fail "no pty link"
[ -n "$tcp" ] || fail "no tcp address"

out=$("$BTF" rig status --connect-wait 0.2 --controller "main=$link")
grep -q "state Alarm" <<<"$out" || fail "status: $out"
grep -q "settings match the rig" <<<"$out" || fail "status: $out"
grep -q "locked since power-up" <<<"$out" || fail "status gives no reason for the Alarm: $out"
grep -q "btf rig unlock" <<<"$out" || fail "status gives no unlock hint: $out"

# A fresh connection does not trust positions: goto refuses (exit 1) until homed.
if "$BTF" rig goto --connect-wait 0.2 --controller "main=$link" --view 45,30 --light 30,200 2>"$work/err"; then
    fail "goto moved without homing"
fi
grep -q "not trusted" "$work/err" || fail "$(cat "$work/err")"

"$BTF" rig home --connect-wait 0.2 --controller "main=$tcp" | grep -q "^homed" || fail "home over TCP"
out=$("$BTF" rig goto --connect-wait 0.2 --controller "main=$link" --home --view 45,30 --light 30,200)
grep -q "view  theta=45.00 phi=30.00 (off by 0.000 deg)" <<<"$out" || fail "goto: $out"
out=$("$BTF" rig goto --connect-wait 0.2 --controller "main=$tcp" --trust-position --view 60,90 --light 25,0)
grep -q "light theta=25.00 phi=0.00 (off by 0.000 deg)" <<<"$out" || fail "goto tcp: $out"

# Operator commands: jog within limits, refuse beyond them and too close to the light.
out=$("$BTF" rig jog --connect-wait 0.2 --controller "main=$link" camera_tilt -5)
grep -q "jogged camera_tilt -5.000 deg" <<<"$out" || fail "jog: $out"
set +e
"$BTF" rig jog --connect-wait 0.2 --controller "main=$link" camera_tilt 90 2>"$work/err"; rc=$?
set -e
[ "$rc" -eq 2 ] || fail "jog beyond the limit gave exit $rc"
grep -q "outside its range \[0, 80\]" "$work/err" || fail "$(cat "$work/err")"
set +e
"$BTF" rig goto --connect-wait 0.2 --controller "main=$link" --view 45,10 --light 45,10 2>"$work/err"; rc=$?
set -e
[ "$rc" -eq 2 ] || fail "goto onto the light gave exit $rc"
grep -q "minimum separation" "$work/err" || fail "$(cat "$work/err")"
out=$("$BTF" rig watch --connect-wait 0.2 --controller "main=$link" --count 2 --interval 0.05)
[ "$(grep -c "main Idle" <<<"$out")" -eq 2 ] || fail "watch: $out"
out=$(printf '?\n$#\nG5\n' | "$BTF" rig console --connect-wait 0.2 --controller "main=$tcp")
grep -q "<Idle|" <<<"$out" || fail "console status: $out"
grep -q "error:20 (Unsupported" <<<"$out" || fail "console error in words: $out"

# A port that does not exist: exit 2, naming the controller and how to find ports.
set +e
"$BTF" rig status --connect-wait 0.2 --controller "main=/dev/ttyUSB-nope" 2>"$work/err"; rc=$?
set -e
[ "$rc" -eq 2 ] || fail "missing port gave exit $rc"
grep -q "controller 'main'.*btf rig ports" "$work/err" || fail "$(cat "$work/err")"

# Bad input exits 2 with a one-line message naming the option.
set +e
"$BTF" rig goto --connect-wait 0.2 --controller "main=$link" --view 95,0 --light 0,0 2>"$work/err"; rc=$?
set -e
[ "$rc" -eq 2 ] || fail "bad --view gave exit $rc"
grep -q -- '--view: "95,0": theta 95 is outside \[0, 90\] degrees' "$work/err" || fail "$(cat "$work/err")"
set +e
"$BTF" rig status --connect-wait 0.2 --controller "side=$link" 2>"$work/err"; rc=$?
set -e
[ "$rc" -eq 2 ] || fail "unknown controller gave exit $rc"

# A board whose settings differ from the rig: status reports it, home refuses (exit 1).
"$BTF" rig show --rig arm4 | sed 's/steps_per_deg: 80 /steps_per_deg: 100 /' >"$work/rig.yaml"
grep -q "steps_per_deg: 100" "$work/rig.yaml" || fail "btf rig show: $(cat "$work/rig.yaml")"
out=$("$BTF" rig status --connect-wait 0.2 --rig "$work/rig.yaml" --controller "main=$link")
grep -q 'settings mismatch: \$100=80 but the rig has steps per degree 100' <<<"$out" || fail "$out"
set +e
"$BTF" rig home --connect-wait 0.2 --rig "$work/rig.yaml" --controller "main=$link" 2>"$work/err"; rc=$?
set -e
[ "$rc" -eq 1 ] || fail "mismatch gave exit $rc"
grep -q "settings differ from the rig file" "$work/err" || fail "$(cat "$work/err")"

# configure shows the difference, refuses without a terminal or --yes, then writes it.
set +e
"$BTF" rig configure --connect-wait 0.2 --rig "$work/rig.yaml" --controller "main=$link" </dev/null >"$work/out" 2>"$work/err"; rc=$?
set -e
[ "$rc" -eq 2 ] || fail "configure without --yes gave exit $rc"
grep -q 'would write: \$100=100' "$work/out" || fail "configure: $(cat "$work/out")"
out=$("$BTF" rig configure --yes --connect-wait 0.2 --rig "$work/rig.yaml" --controller "main=$link")
grep -q "match the rig file" <<<"$out" || fail "configure --yes: $out"
out=$("$BTF" rig status --connect-wait 0.2 --rig "$work/rig.yaml" --controller "main=$link")
grep -q "settings match the rig" <<<"$out" || fail "after configure: $out"

# An injected alarm is reported in words.
"$BTF" -q rig simulate --pty-link "$work/faulty" --time-scale 50 --fault "alarm:match=G53,code=1" \
    >/dev/null &
pids+=($!)
for _ in $(seq 100); do [ -L "$work/faulty" ] && break; sleep 0.05; done
set +e
"$BTF" rig goto --connect-wait 0.2 --controller "main=$work/faulty" --home --view 45,30 --light 30,200 2>"$work/err"
rc=$?
set -e
[ "$rc" -eq 1 ] || fail "alarm gave exit $rc"
grep -q "ALARM:1 (Hard limit triggered" "$work/err" || fail "$(cat "$work/err")"
set +e
"$BTF" rig simulate --fault "explode:line=1" 2>"$work/err"; rc=$?
set -e
[ "$rc" -eq 2 ] || fail "bad --fault gave exit $rc"
echo "rig CLI end-to-end: ok"
