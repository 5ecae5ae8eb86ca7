#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The Debian package (cmake/install.cmake, issue 12): cpack builds it from this build tree; it is
# unpacked in a scratch root and what it installs is run from there: the three programs, the
# server's configuration check on the installed config, the man pages, the unit file's paths, the
# sysusers line (systemd-sysusers --dry-run against the scratch root) and the package's control
# data (Depends from dpkg-shlibdeps, the postinst, the conffiles). Plus: deploy/winnowd.json is
# the server's embedded default.
set -euo pipefail
: "${BUILD_DIR:?}" "${SOURCE_DIR:?}" "${WORK:?}"
rm -rf "$WORK"; mkdir -p "$WORK"
fail() { echo "FAIL: $*" >&2; exit 1; }
cd "$WORK"
cpack --config "$BUILD_DIR/CPackConfig.cmake" >cpack.log 2>&1 || { cat cpack.log >&2; fail "cpack"; }
debs=(winnow_*.deb); [[ ${#debs[@]} == 1 && -f ${debs[0]} ]] || fail "expected one .deb, got: ${debs[*]}"
deb=${debs[0]}
echo "package: $deb, $(stat -c %s "$deb") bytes" >&2

info=$(dpkg-deb -I "$deb")
grep -q "^ Package: winnow$" <<<"$info" || fail "control: no Package: winnow"
grep -q "^ Depends: .*libddsc0debian" <<<"$info" || fail "control: Depends lacks Cyclone DDS (dpkg-shlibdeps): $info"
grep -q "^ Depends: .*libhdf5" <<<"$info" || fail "control: Depends lacks HDF5"
grep -q "postinst" <<<"$info" || fail "control: no postinst"
dpkg-deb --ctrl-tarfile "$deb" | tar -xO ./conffiles >conffiles
for f in winnowd.json cyclonedds-lan.xml cyclonedds-unicast.xml cyclonedds-loopback.xml; do
  grep -qx "/etc/winnow/$f" conffiles || fail "/etc/winnow/$f is not a conffile"
done

root=$WORK/root
dpkg-deb -x "$deb" "$root"
for f in usr/bin/winnowd usr/bin/winnow usr/bin/winnow-run etc/winnow/winnowd.json lib/systemd/system/winnowd.service \
         usr/lib/sysusers.d/winnow.conf usr/share/man/man1/winnow.1.gz usr/share/man/man1/winnowd.1.gz \
         usr/share/man/man1/winnow-run.1.gz usr/share/doc/winnow/fields.md usr/share/doc/winnow/examples/jobs/tiny.json \
         usr/share/bash-completion/completions/winnow; do
  [[ -e $root/$f ]] || fail "the package lacks /$f"
done
# The programs as installed.
[[ $("$root/usr/bin/winnow" --version) == "winnow 0.1.0" ]] || fail "winnow --version"
[[ $("$root/usr/bin/winnow-run" --version) == "winnow-run 0.1.0" ]] || fail "winnow-run --version"
"$root/usr/bin/winnowd" --check --config "$root/etc/winnow/winnowd.json" --archive-dir "$WORK/archive" >check.json \
  || fail "winnowd --check on the installed configuration"
# The unit's paths are the package's, and its user is the one sysusers makes.
unit=$root/lib/systemd/system/winnowd.service
exec_start=$(sed -n 's/^ExecStart=//p' "$unit")
[[ ${exec_start%% *} == /usr/bin/winnowd ]] || fail "ExecStart runs ${exec_start%% *}, not the installed /usr/bin/winnowd"
grep -q -- "--config /etc/winnow/winnowd.json" <<<"$exec_start" || fail "ExecStart's config is not /etc/winnow/winnowd.json"
grep -q "^Environment=CYCLONEDDS_URI=file:///etc/winnow/cyclonedds-lan.xml$" "$unit" || fail "the unit's DDS configuration"
grep -q "^User=winnow$" "$unit" || fail "the unit's user"
out=$(systemd-sysusers --root="$root" --dry-run "$root/usr/lib/sysusers.d/winnow.conf" 2>&1) || fail "systemd-sysusers: $out"
grep -q "Creating user 'winnow'" <<<"$out" || fail "sysusers would not create the winnow user: $out"
# The man pages render and name their program.
for p in winnow winnowd winnow-run; do
  zcat "$root/usr/share/man/man1/$p.1.gz" | grep -q "^\.TH \"\?$(tr a-z A-Z <<<"$p")" || fail "man page of $p"
done
# The installed completion is the program's own and loads in bash.
bash -c "source '$root/usr/share/bash-completion/completions/winnow' && complete -p winnow" >/dev/null || fail "the bash completion does not load"
cmp -s "$root/usr/share/bash-completion/completions/winnow" <("$root/usr/bin/winnow" completion bash) || fail "the installed completion is not winnow's"
# deploy/winnowd.json is the embedded default, field for field.
python3 - "$SOURCE_DIR/deploy/winnowd.json" "$root/usr/bin/winnowd" <<'PY' || fail "deploy/winnowd.json is not winnowd's embedded default"
import json, subprocess, sys
shipped = json.load(open(sys.argv[1]))
embedded = json.loads(subprocess.run([sys.argv[2], "--print-default-config"], check=True, capture_output=True, text=True).stdout)
assert shipped == embedded, {k: (shipped.get(k), embedded.get(k)) for k in set(shipped) | set(embedded) if shipped.get(k) != embedded.get(k)}
PY
echo "package: installs $(dpkg-deb -c "$deb" | grep -vc '/$') files; every check passed" >&2
