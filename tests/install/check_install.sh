#!/bin/sh
# check_install.sh BUILD_DIR MAX_EXPOSURE: what cavemap ships, checked as a packager would.
#  1. `cmake --install` for /usr into a staging directory lays out every file where Debian
#     expects it, and the unit names the installed daemon and configuration.
#  2. `systemd-analyze verify` accepts the unit; `systemd-analyze security` scores its exposure
#     at or below MAX_EXPOSURE.
#  3. `cpack -G DEB` builds a package whose contents, control fields, conffiles and maintainer
#     scripts `dpkg-deb` can read back.
set -eu
build=$(cd "$1" && pwd)
max_exposure=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "check_install: $*" >&2; exit 1; }

# 1. Layout.
DESTDIR="$work/stage" cmake --install "$build" --prefix /usr > "$work/install.log"
for f in usr/sbin/cavemapd usr/bin/cavemap usr/lib/systemd/system/cavemapd.service \
         usr/lib/sysusers.d/cavemap.conf usr/lib/udev/rules.d/60-cavemap.rules \
         etc/cavemap/cavemapd.json usr/share/doc/cavemap/cavemapd.sample.json \
         usr/share/doc/cavemap/README.md usr/share/doc/cavemap/config.md \
         usr/share/cavemap/web/index.html usr/share/cavemap/web/viewer.js \
         usr/share/cavemap/web/viewer.css; do
  [ -e "$work/stage/$f" ] || fail "missing /$f after install"
done
[ -x "$work/stage/usr/sbin/cavemapd" ] || fail "cavemapd is not executable"
unit="$work/stage/usr/lib/systemd/system/cavemapd.service"
grep -qx 'ExecStart=/usr/sbin/cavemapd --config /etc/cavemap/cavemapd.json' "$unit" ||
  fail "unexpected ExecStart: $(grep ExecStart "$unit")"
grep -qx 'Type=notify' "$unit" || fail "unit is not Type=notify"
grep -q '^WatchdogSec=' "$unit" || fail "unit has no watchdog"
# Nothing a user did not ask for: no tests, no benchmarks, no headers.
extra=$(cd "$work/stage" && find . -type f | grep -Ev '^\./(usr/sbin/cavemapd|usr/bin/cavemap|usr/lib/systemd/system/cavemapd.service|usr/lib/sysusers.d/cavemap.conf|usr/lib/udev/rules.d/60-cavemap.rules|etc/cavemap/cavemapd.json|usr/share/doc/cavemap/.*|usr/share/cavemap/web/(index.html|viewer.js|viewer.css))$' || true)
[ -z "$extra" ] || fail "unexpected files installed: $extra"
# The installed configuration is the sample, and the installed daemon accepts it.
"$work/stage/usr/sbin/cavemapd" --check-config "$work/stage/etc/cavemap/cavemapd.json" > /dev/null ||
  fail "the installed configuration does not validate"
# An existing configuration is never overwritten by a reinstall.
echo '{"log_level":"debug"}' > "$work/stage/etc/cavemap/cavemapd.json"
DESTDIR="$work/stage" cmake --install "$build" --prefix /usr > /dev/null
grep -q debug "$work/stage/etc/cavemap/cavemapd.json" || fail "reinstall overwrote the configuration"

# 2. The unit, checked by systemd itself. verify needs the ExecStart binary to exist on this
# machine's paths, so check a copy that points at the staged daemon.
sed "s|^ExecStart=/usr/sbin/cavemapd|ExecStart=$work/stage/usr/sbin/cavemapd|" "$unit" > "$work/cavemapd.service"
systemd-analyze verify "$work/cavemapd.service" || fail "systemd-analyze verify rejected the unit"
score=$(systemd-analyze security --offline=yes "$work/cavemapd.service" 2>&1 |
        sed -n 's/.*Overall exposure level for cavemapd.service: \([0-9.]*\).*/\1/p')
[ -n "$score" ] || fail "no exposure score from systemd-analyze security"
echo "systemd-analyze security: exposure $score (bound $max_exposure)"
awk -v s="$score" -v m="$max_exposure" 'BEGIN { exit !(s <= m) }' ||
  fail "exposure $score is above $max_exposure"

# 3. The Debian package.
(cd "$work" && cpack --config "$build/CPackConfig.cmake" -G DEB \
   -D CPACK_PACKAGING_INSTALL_PREFIX=/usr -B "$work/deb" > "$work/cpack.log" 2>&1) ||
  { cat "$work/cpack.log"; fail "cpack failed"; }
deb=$(ls "$work"/deb/cavemap_*.deb 2>/dev/null | head -n 1)
[ -n "$deb" ] || fail "cpack made no .deb"
dpkg-deb --info "$deb" > "$work/info"
grep -q '^ Package: cavemap$' "$work/info" || fail "package name"
grep -q '^ Depends:.*libspdlog' "$work/info" || fail "Depends lacks the shared libraries: $(grep Depends "$work/info")"
grep -q '^ Depends:.*libjs-three' "$work/info" || fail "Depends lacks libjs-three (the viewer's three.js)"
dpkg-deb --contents "$deb" > "$work/contents"
for f in ./usr/sbin/cavemapd ./usr/bin/cavemap ./usr/lib/systemd/system/cavemapd.service \
         ./usr/lib/sysusers.d/cavemap.conf ./usr/lib/udev/rules.d/60-cavemap.rules \
         ./etc/cavemap/cavemapd.json ./usr/share/cavemap/web/viewer.js; do
  grep -q " $f\$" "$work/contents" || fail "package lacks $f"
done
dpkg-deb --ctrl-tarfile "$deb" | tar -t > "$work/control"
for f in ./postinst ./prerm ./postrm ./conffiles; do
  grep -qx "$f" "$work/control" || fail "package lacks maintainer file $f"
done
dpkg-deb --ctrl-tarfile "$deb" | tar -xO ./conffiles | grep -qx /etc/cavemap/cavemapd.json ||
  fail "the configuration is not a conffile"
dpkg-deb --ctrl-tarfile "$deb" | tar -xO ./postinst | grep -q systemd-sysusers ||
  fail "postinst does not create the user"
echo "check_install: $(basename "$deb") OK ($(wc -l < "$work/contents") entries)"
