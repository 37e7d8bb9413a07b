#!/bin/sh
# check_package.sh CMAKE BUILD SOURCE PREFIX DATADIR VERSION (ctest package_install_check, docs/package.md):
# what the package holds, without cpack: `cmake --install` staged with DESTDIR, its file list against the package's
# (the programs, the data, the unit, sysusers/tmpfiles, the conffiles, the docs, nothing else); the staged facelightd's
# --face-model default in DATADIR and the build tree's in SOURCE/assets; the maintainer scripts (executable, sh -n,
# and run against a scratch DPKG_ROOT with the systemd helpers stubbed: remove keeps the recordings and the
# configuration, purge removes them).
set -eu
cmake=$1 build=$2 src=$3 prefix=$4 datadir=$5 version=$6
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
stage=$tmp/stage
failures=0
fail() { echo "FAIL: $*" >&2; failures=$((failures + 1)); }

DESTDIR=$stage "$cmake" --install "$build" >"$tmp/install.log" || { cat "$tmp/install.log" >&2; exit 1; }

# ---- the file list ----
programs="facelightd facelightctl facelight-record facelight-export facelight-calibrate facelight-sun"
docdir=$prefix/share/doc/facelight
expected="
/lib/systemd/system/facelightd.service
$prefix/lib/sysusers.d/facelight.conf
$prefix/lib/tmpfiles.d/facelight.conf
$datadir/face_model.flfm
$datadir/direction_map.fldm
$datadir/models/arch.flprt
$datadir/models/column_drum.flprt
$datadir/models/wall_stretch.flprt
$datadir/boards/devkit.toml
$datadir/boards/calibration/devkit_front.yaml
$datadir/boards/calibration/devkit_back.yaml
/etc/facelight/facelightd.env
/etc/facelight/board.toml
/etc/facelight/calibration/devkit_front.yaml
/etc/facelight/calibration/devkit_back.yaml
$docdir/copyright
$docdir/changelog.gz
$docdir/README.md
$docdir/daemon.md
$docdir/package.md
$docdir/board.md"
for f in $expected; do [ -f "$stage$f" ] || fail "not installed: $f"; done
for p in $programs; do
  [ -x "$stage$prefix/bin/$p" ] || fail "not installed executable: $prefix/bin/$p"
  [ -f "$stage$prefix/share/man/man1/$p.1.gz" ] || fail "no manual page: $prefix/share/man/man1/$p.1.gz"
done
# Nothing outside these folders, and no program but the six.
(cd "$stage" && find . ! -type d | sed 's|^\.||' | sort) >"$tmp/files"
while read -r f; do
  case "$f" in
    "$prefix/bin/"*) case " $programs " in *" ${f##*/} "*) ;; *) fail "a program the package leaves out: $f" ;; esac ;;
    "$prefix/share/man/man1/"*.1.gz) p=${f##*/}; case " $programs " in *" ${p%.1.gz} "*) ;; *) fail "$f" ;; esac ;;
    "$datadir/"* | "$docdir/"* | /etc/facelight/* | /lib/systemd/system/facelightd.service) ;;
    "$prefix/lib/sysusers.d/facelight.conf" | "$prefix/lib/tmpfiles.d/facelight.conf") ;;
    *) fail "unexpected file: $f" ;;
  esac
done <"$tmp/files"
# The conffiles are exactly the files under /etc.
grep '^/etc/' "$tmp/files" >"$tmp/etc"
sort "$build/package/debian/conffiles" | diff "$tmp/etc" - >&2 || fail "conffiles differ from the files in /etc"
grep -q "^ExecStart=$prefix/bin/facelightd " "$stage/lib/systemd/system/facelightd.service" ||
  [ "$prefix" != /usr ] || fail "the unit's ExecStart is not $prefix/bin/facelightd"
head -n1 "$src/package/changelog" | grep -q "^facelight ($version) " || fail "package/changelog is not at $version"

# ---- the defaults: installed -> DATADIR, build tree -> the checkout ----
help=$("$stage$prefix/bin/facelightd" --help) || fail "the staged facelightd --help failed"
echo "$help" | grep -- '--face-model' | grep -qF "$datadir/face_model.flfm" ||
  fail "the staged facelightd's --face-model default is not $datadir/face_model.flfm: $(echo "$help" | grep -- --face-model)"
help=$("$build/firmware/daemon/facelightd" --help) || fail "the build tree's facelightd --help failed"
echo "$help" | grep -- '--face-model' | grep -qF "$src/assets/face_model.flfm" ||
  fail "the build tree's facelightd's --face-model default is not the checkout's: $(echo "$help" | grep -- --face-model)"
"$stage$prefix/bin/facelightd" --version | grep -q "^facelightd $version (commit " || fail "facelightd --version"

# ---- the maintainer scripts ----
for s in postinst prerm postrm; do
  f=$src/package/debian/$s
  [ -x "$f" ] || fail "$s is not executable"
  sh -n "$f" || fail "$s: sh -n"
  grep -q '^set -e$' "$f" || fail "$s has no set -e"
done
# Started and stopped only where systemd runs, through the Debian helpers (not systemctl start/stop).
grep -q 'deb-systemd-invoke "$action"' "$src/package/debian/postinst" || fail "postinst does not start the unit"
grep -q 'deb-systemd-invoke stop' "$src/package/debian/prerm" || fail "prerm does not stop the unit"
for s in postinst prerm; do
  grep -q '\[ -d /run/systemd/system \]' "$src/package/debian/$s" || fail "$s is not guarded by /run/systemd/system"
done
# Run against a scratch root, the tools stubbed: each call logged.
mkdir -p "$tmp/bin"
for t in deb-systemd-helper deb-systemd-invoke systemctl systemd-sysusers systemd-tmpfiles; do
  printf '#!/bin/sh\necho "%s $*" >>"%s"\n' "$t" "$tmp/calls" >"$tmp/bin/$t"
  chmod +x "$tmp/bin/$t"
done
root=$tmp/root
mkdir -p "$root/var/lib/facelight/recordings" "$root/etc/facelight"
echo rec >"$root/var/lib/facelight/recordings/session.flrec"
echo board >"$root/etc/facelight/board.toml"
run() { PATH="$tmp/bin:$PATH" DPKG_ROOT=$root sh "$src/package/debian/$1" "$2" || fail "$1 $2 exited $?"; }
run postinst configure
grep -q "^systemd-sysusers --root=$root facelight.conf" "$tmp/calls" || fail "postinst did not run systemd-sysusers"
grep -q "^systemd-tmpfiles --root=$root --create facelight.conf" "$tmp/calls" || fail "postinst: systemd-tmpfiles"
grep -q "^deb-systemd-helper enable facelightd.service" "$tmp/calls" || fail "postinst did not enable the unit"
grep -q "^deb-systemd-invoke" "$tmp/calls" && fail "postinst started the unit under DPKG_ROOT"
run prerm remove
run postrm remove
[ -f "$root/var/lib/facelight/recordings/session.flrec" ] || fail "postrm remove deleted the recordings"
[ -f "$root/etc/facelight/board.toml" ] || fail "postrm remove deleted the configuration"
run postrm purge
[ -e "$root/var/lib/facelight" ] && fail "postrm purge kept /var/lib/facelight"
[ -e "$root/etc/facelight" ] && fail "postrm purge kept /etc/facelight"
grep -q "^deb-systemd-helper purge facelightd.service" "$tmp/calls" || fail "postrm purge left the unit's state"

[ "$failures" -eq 0 ] || { echo "check_package: $failures failure(s)" >&2; exit 1; }
echo "check_package: $(wc -l <"$tmp/files") files as expected; defaults, --version and maintainer scripts checked"
