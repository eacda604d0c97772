#!/usr/bin/env bash
# Run test binaries on Debian's own kernel under qemu, with vcan interfaces, for hosts whose
# kernel has no CAN (socket(PF_CAN) fails with EAFNOSUPPORT). Binaries are best linked statically;
# a dynamically linked one (e.g. an ASan+UBSan build) brings the libraries ldd lists.
#
#   tools/vcan-vm/run-vcan-vm.sh [options] [BINARY ...]
#
# BINARY: a GoogleTest binary, run in the guest; it passes when it exits 0 with no test skipped.
# Options:
#   --work-dir DIR    where the initramfs and the console log go (default: a temporary directory,
#                     removed afterwards unless --keep)
#   --timeout SEC     limit for the whole qemu run (default 110)
#   --env NAME=VALUE  extra environment for the binaries in the guest (repeatable)
#   --allow-skips     do not fail when a GoogleTest binary reports skipped tests
#   --no-install      never run apt-get (missing packages: skip)
#   --keep            keep the temporary work directory
#   --copy FILE       put FILE (a program: debug information stripped, the libraries ldd lists
#                     and the dynamic loader copied along, at the host's paths, where the guest's
#                     loader finds them in its default directories) into the guest's /usr/bin
#                     (repeatable)
#   --script FILE     a shell script, run in the guest with busybox sh after the binaries, in the
#                     environment below; it passes when it exits 0 (repeatable)
#   --share DIR       the host directory DIR appears read-write as /share in the guest (9p over
#                     virtio): inputs for the scripts and the way results come back
#   --memory MIB      guest memory (default 512)
#   --cache DIR       where the kernel image unpacked for booting is kept between runs (default:
#                     the work directory; runs sharing DIR unpack it once, under a lock)
#
# What it does: installs qemu-system-x86, linux-image-amd64, busybox-static and cpio when missing
# (as root; otherwise names them and skips), builds an initramfs from busybox-static, the four CAN
# modules of the installed Debian kernel (can, can-raw, can-dev, vcan, and with --share those of
# 9p over virtio: file paths from the package, never the running kernel's modinfo), the binaries
# and the files of --copy and --script; boots it with qemu-system-x86_64 -accel tcg (the kernel's
# uncompressed image through its PVH entry when the kernel has one, else the bzImage, which would
# spend seconds of emulated time unpacking itself); the guest creates vcan0 (mtu 72, up), vcan1
# (mtu 16, up) and vcan2 (down), runs every binary with MC_REQUIRE_VCAN=1 (GoogleTest's skips for
# a missing vcan become failures), then every --script, and reports through isa-debug-exit. The
# console (serial) output is printed and parsed here: the run passes only when every binary and
# script exited 0 and no GoogleTest test was skipped. Each one's output is also written to
# WORK_DIR/NAME.log.
#
# Exit: 0 passed, 1 failed, 2 usage or setup error, 77 skipped (qemu or the kernel package cannot
# be installed on this machine).
set -uo pipefail

say() { printf 'vcan-vm: %s\n' "$*" >&2; }
skip() {
  say "SKIP: $*"
  exit 77
}
die() {
  say "ERROR: $*"
  exit 2
}

work_dir=""
timeout_s=110
allow_skips=0
no_install=0
keep=0
extra_env=()
bins=()
copies=()
scripts=()
share=""
memory=512
cache=""
while [ $# -gt 0 ]; do
  case "$1" in
    --work-dir) work_dir=${2:?--work-dir needs a directory}; shift 2 ;;
    --timeout) timeout_s=${2:?--timeout needs seconds}; shift 2 ;;
    --env)
      [[ ${2:-} == *=* ]] || die "--env needs NAME=VALUE"
      extra_env+=("$2"); shift 2 ;;
    --allow-skips) allow_skips=1; shift ;;
    --no-install) no_install=1; shift ;;
    --keep) keep=1; shift ;;
    --copy) copies+=("${2:?--copy needs a file}"); shift 2 ;;
    --script) scripts+=("${2:?--script needs a file}"); shift 2 ;;
    --share) share=${2:?--share needs a directory}; shift 2 ;;
    --cache) cache=${2:?--cache needs a directory}; shift 2 ;;
    --memory)
      [[ ${2:-} =~ ^[0-9]+$ ]] || die "--memory needs MiB"
      memory=$2; shift 2 ;;
    -h | --help) awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0"; exit 0 ;;
    --) shift; bins+=("$@"); break ;;
    -*) die "unknown option $1 (see --help)" ;;
    *) bins+=("$1"); shift ;;
  esac
done
[ ${#bins[@]} -gt 0 ] || [ ${#scripts[@]} -gt 0 ] || die "no test binaries or scripts given (see --help)"
for b in "${bins[@]}" "${copies[@]}"; do
  [ -f "$b" ] && [ -x "$b" ] || die "$b does not exist or is not executable"
done
for s in "${scripts[@]}"; do
  [ -f "$s" ] && [ -r "$s" ] || die "script $s does not exist or is not readable"
done
if [ -n "$share" ]; then
  [ -d "$share" ] || die "--share $share is not a directory"
  share=$(cd "$share" && pwd)
  case "$share" in *,*) die "--share: the path must not contain a comma (qemu option syntax)" ;; esac
fi

# ---- packages ------------------------------------------------------------------------------------
pkg_installed() { dpkg-query -W -f='${Status}' "$1" 2>/dev/null | grep -q 'install ok installed'; }
missing=()
command -v qemu-system-x86_64 >/dev/null 2>&1 || missing+=(qemu-system-x86)
pkg_installed linux-image-amd64 || missing+=(linux-image-amd64)
pkg_installed busybox-static || missing+=(busybox-static)
command -v cpio >/dev/null 2>&1 || missing+=(cpio)
if [ ${#missing[@]} -gt 0 ]; then
  if [ "$(id -u)" -ne 0 ] || [ $no_install -eq 1 ] || ! command -v apt-get >/dev/null 2>&1; then
    skip "missing Debian packages: ${missing[*]}; install them with:" \
      "sudo apt-get install -y --no-install-recommends ${missing[*]}"
  fi
  say "installing ${missing[*]}"
  apt_install() {
    DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends \
      -o DPkg::Lock::Timeout=600 "${missing[@]}"
  }
  if ! apt_install >"${TMPDIR:-/tmp}/vcan-vm-apt.$$.log" 2>&1; then
    apt-get update -q >>"${TMPDIR:-/tmp}/vcan-vm-apt.$$.log" 2>&1
    if ! apt_install >>"${TMPDIR:-/tmp}/vcan-vm-apt.$$.log" 2>&1; then
      tail -n 15 "${TMPDIR:-/tmp}/vcan-vm-apt.$$.log" >&2
      rm -f "${TMPDIR:-/tmp}/vcan-vm-apt.$$.log"
      skip "could not install ${missing[*]} (apt-get failed, see above)"
    fi
  fi
  rm -f "${TMPDIR:-/tmp}/vcan-vm-apt.$$.log"
fi

# ---- kernel and modules of the installed Debian package ----------------------------------------
kpkg=$(dpkg-query -W -f='${Depends}' linux-image-amd64 2>/dev/null | tr ',|' '\n' |
  sed -n 's/^ *\(linux-image-[0-9][^ ]*\).*/\1/p' | head -n 1)
[ -n "$kpkg" ] || die "cannot tell which kernel linux-image-amd64 depends on"
kver=${kpkg#linux-image-}
kernel=/boot/vmlinuz-$kver
moddir=/lib/modules/$kver/kernel
[ -r "$kernel" ] || die "$kernel is missing or unreadable (package $kpkg)"
find_module() {  # relative path without .ko
  local f
  for f in "$moddir/$1.ko" "$moddir/$1.ko.xz" "$moddir/$1.ko.zst" "$moddir/$1.ko.gz"; do
    [ -f "$f" ] && { echo "$f"; return 0; }
  done
  return 1
}
modules=(net/can/can net/can/can-raw drivers/net/can/dev/can-dev drivers/net/can/vcan)
if [ -n "$share" ]; then  # 9p over virtio-pci, in load order (dependencies first)
  modules+=(drivers/virtio/virtio_ring drivers/virtio/virtio drivers/virtio/virtio_pci_legacy_dev
            drivers/virtio/virtio_pci_modern_dev drivers/virtio/virtio_pci net/9p/9pnet
            net/9p/9pnet_virtio fs/netfs/netfs fs/fscache/fscache fs/9p/9p)
fi
busybox=$(dpkg -L busybox-static 2>/dev/null | grep -E '/busybox$' | head -n 1)
[ -n "$busybox" ] && [ -x "$busybox" ] || die "busybox-static is installed but its binary was not found"

# ---- initramfs -----------------------------------------------------------------------------------
temp_work=0
if [ -z "$work_dir" ]; then
  work_dir=$(mktemp -d "${TMPDIR:-/tmp}/vcan-vm.XXXXXX") || die "mktemp failed"
  if [ $keep -eq 0 ]; then
    temp_work=1
    trap 'rm -rf "$work_dir"' EXIT
  fi
fi
mkdir -p "$work_dir" || die "cannot create $work_dir"
work_dir=$(cd "$work_dir" && pwd)
root=$work_dir/rootfs
rm -rf "$root"
mkdir -p "$root"/{bin,sbin,dev,proc,sys,tmp,share,lib/modules,tests,scripts,usr/bin} ||
  die "cannot populate $root"
cp "$busybox" "$root/bin/busybox"
# the shell for /init; /init links the other applets itself (busybox --install), one process
# in the guest instead of hundreds of ln here
ln -s busybox "$root/bin/sh"
mod_names=()
for m in "${modules[@]}"; do
  src=$(find_module "$m") || die "kernel module $m.ko not found under $moddir"
  name=$(basename "$m")
  case "$src" in
    *.ko) cp "$src" "$root/lib/modules/$name.ko" ;;
    *.xz) xz -dc "$src" >"$root/lib/modules/$name.ko" || die "cannot unpack $src" ;;
    *.zst) zstd -qdc "$src" >"$root/lib/modules/$name.ko" || die "cannot unpack $src" ;;
    *.gz) gzip -dc "$src" >"$root/lib/modules/$name.ko" || die "cannot unpack $src" ;;
  esac
  mod_names+=("$name")
done
put_program() {  # SOURCE DEST_DIR: the program without debug information, plus its libraries
  local name dest
  name=$(basename "$1")
  dest=$2/$name
  [ -e "$dest" ] && die "two programs named $name for $2 in the guest"
  # debug information is of no use in the guest and slows down unpacking the initramfs
  if command -v strip >/dev/null 2>&1; then
    strip --strip-debug -o "$dest" "$1" 2>/dev/null || cp "$1" "$dest"
  else
    cp "$1" "$dest"
  fi
  chmod 755 "$dest"
  # a dynamically linked program (a sanitizer build, can-utils) brings the libraries ldd lists
  if ldd "$1" >/dev/null 2>&1; then
    for lib in $(ldd "$1" | sed -n 's/.*=> \(\/[^ ]*\) (.*/\1/p; s/^[[:space:]]*\(\/[^ ]*\) (.*/\1/p'); do
      cp --parents -L "$lib" "$root" || die "cannot copy $lib for $name"
    done
  fi
}
test_names=()
for b in "${bins[@]}"; do
  put_program "$b" "$root/tests"
  test_names+=("$(basename "$b")")
done
for c in "${copies[@]}"; do
  put_program "$c" "$root/usr/bin"
done
script_names=()
for s in "${scripts[@]}"; do
  name=$(basename "$s")
  [ -e "$root/scripts/$name" ] && die "two scripts named $name"
  cp "$s" "$root/scripts/$name"
  chmod 755 "$root/scripts/$name"
  script_names+=("$name")
done
{
  for kv in "${extra_env[@]}"; do printf 'export %q\n' "$kv"; done
} >"$root/env.sh"

cat >"$root/init" <<EOF
#!/bin/sh
/bin/busybox --install -s /bin
export PATH=/bin:/sbin:/usr/bin
mount -t proc proc /proc
mount -t sysfs sysfs /sys
mount -t devtmpfs devtmpfs /dev 2>/dev/null
echo "@@VM init \$(cut -d' ' -f1 /proc/uptime)"
verdict() {  # 0 pass, 1 fail: qemu exits with (value << 1) | 1
  echo "@@VM done \$(cut -d' ' -f1 /proc/uptime) verdict=\$1"
  printf "\\\\00\$1" | dd of=/dev/port bs=1 seek=244 count=1 2>/dev/null
  poweroff -f
}
for m in ${mod_names[*]}; do
  insmod /lib/modules/\$m.ko || { echo "@@VM insmod \$m failed"; verdict 1; }
done
ip link add dev vcan0 type vcan && ip link set vcan0 mtu 72 up &&
  ip link add dev vcan1 type vcan && ip link set vcan1 mtu 16 up &&
  ip link add dev vcan2 type vcan || { echo "@@VM creating vcan0..2 failed"; verdict 1; }
ip link show | grep vcan
if [ -n "$share" ]; then
  mount -t 9p -o trans=virtio,version=9p2000.L,msize=262144 mcshare /share ||
    { echo "@@VM mounting the 9p share failed"; verdict 1; }
fi
export MC_REQUIRE_VCAN=1 MC_VCAN_FD=vcan0 MC_VCAN_CLASSIC=vcan1 MC_VCAN_DOWN=vcan2
export GTEST_COLOR=no HOME=/tmp
. /env.sh
echo "@@VM tests \$(cut -d' ' -f1 /proc/uptime)"
all=0
for t in ${test_names[*]}; do
  echo "@@VM begin \$t"
  (cd /tmp && /tests/\$t)
  rc=\$?
  echo "@@VM end \$t rc=\$rc"
  [ \$rc -eq 0 ] || all=1
done
for t in ${script_names[*]}; do
  echo "@@VM begin \$t"
  (cd /tmp && sh /scripts/\$t)
  rc=\$?
  echo "@@VM end \$t rc=\$rc"
  [ \$rc -eq 0 ] || all=1
done
[ -z "$share" ] || { sync; umount /share; }
verdict \$all
EOF
chmod 755 "$root/init"
# uncompressed: unpacking a gzip archive costs the emulated guest about a second
initrd=$work_dir/initramfs.cpio
(cd "$root" && find . | LC_ALL=C sort | cpio -o -H newc --quiet) >"$initrd" ||
  die "building the initramfs failed"

# The bzImage decompresses its XZ payload itself, which under emulation takes several seconds.
# A kernel built with CONFIG_PVH boots from the uncompressed ELF image just as well (qemu's PVH
# entry): unpack it here once per kernel version, else boot the bzImage.
boot_kernel=$kernel
cache=${cache:-$work_dir}
mkdir -p "$cache" || die "cannot create $cache"
vmlinux=$(cd "$cache" && pwd)/vmlinux-$kver
if grep -q '^CONFIG_PVH=y' "/boot/config-$kver" 2>/dev/null; then
  exec 9>"$vmlinux.lock"
  command -v flock >/dev/null 2>&1 && flock 9
  if [ ! -s "$vmlinux" ] || [ "$vmlinux" -ot "$kernel" ]; then
    python3 - "$kernel" "$vmlinux.tmp" <<'PY' 2>/dev/null && mv "$vmlinux.tmp" "$vmlinux"
import lzma, sys
data = open(sys.argv[1], "rb").read()
at = data.find(b"\xfd7zXZ\x00")
if at < 0:
    sys.exit(1)
elf = lzma.LZMADecompressor(format=lzma.FORMAT_XZ).decompress(data[at:])
if elf[:4] != b"\x7fELF":
    sys.exit(1)
open(sys.argv[2], "wb").write(elf)
PY
    rm -f "$vmlinux.tmp"
  fi
  exec 9>&-
  [ -s "$vmlinux" ] && boot_kernel=$vmlinux
fi
say "kernel $boot_kernel, initramfs $(du -k "$initrd" | cut -f1) KiB, binaries: ${test_names[*]:-none};" \
  "scripts: ${script_names[*]:-none}${share:+; share $share}"

# ---- boot ----------------------------------------------------------------------------------------
log=$work_dir/console.log
t0=$(date +%s.%N)
share_args=()
if [ -n "$share" ]; then
  share_args=(-fsdev "local,id=mcshare,path=$share,security_model=none"
              -device "virtio-9p-pci,fsdev=mcshare,mount_tag=mcshare")
fi
timeout --kill-after=5 "$timeout_s" qemu-system-x86_64 \
  -accel tcg -cpu max -smp 1 -m "$memory" \
  -display none -nodefaults -no-user-config -no-reboot \
  -serial stdio -monitor none -net none \
  -device isa-debug-exit,iobase=0xf4,iosize=0x04 "${share_args[@]}" \
  -kernel "$boot_kernel" -initrd "$initrd" \
  -append "console=ttyS0 quiet loglevel=3 panic=-1" </dev/null 2>&1 | tr -d '\r' | tee "$log"
qrc=${PIPESTATUS[0]}
t1=$(date +%s.%N)

# ---- verdict -------------------------------------------------------------------------------------
fail=0
wall=$(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.1f", b - a }')
t_init=$(sed -n 's/^@@VM init \([0-9.]*\).*/\1/p' "$log" | head -n 1)
t_tests=$(sed -n 's/^@@VM tests \([0-9.]*\).*/\1/p' "$log" | head -n 1)
t_done=$(sed -n 's/^@@VM done \([0-9.]*\).*/\1/p' "$log" | head -n 1)
if [ -n "$t_init" ] && [ -n "$t_tests" ] && [ -n "$t_done" ]; then
  say "timing: wall ${wall} s; guest: /init at ${t_init} s, tests from ${t_tests} s to ${t_done} s" \
    "($(awk -v a="$t_tests" -v b="$t_done" 'BEGIN { printf "%.1f", b - a }') s of tests)"
else
  say "timing: wall ${wall} s (guest markers missing)"
fi
case $qrc in
  1) ;;  # the guest wrote 0: every binary exited 0
  3) say "the guest reported a failure"; fail=1 ;;
  124 | 137) say "qemu did not finish within ${timeout_s} s"; fail=1 ;;
  0) say "the guest stopped without a verdict (kernel panic or poweroff before the tests)"; fail=1 ;;
  *) say "qemu exited with status $qrc"; fail=1 ;;
esac
for t in "${test_names[@]}" "${script_names[@]}"; do
  line=$(grep -E "^@@VM end $t rc=" "$log" | tail -n 1)
  if [ -z "$line" ]; then
    say "$t: no result (it did not finish)"
    fail=1
    continue
  fi
  rc=${line##*rc=}
  # the binary's own output, for reading without the boot noise
  sed -n "/^@@VM begin $t\$/,/^@@VM end $t rc=/p" "$log" >"$work_dir/$t.log"
  if [[ " ${script_names[*]} " == *" $t "* ]]; then
    if [ "$rc" != 0 ]; then
      say "$t: FAILED (exit status $rc)"
      fail=1
    else
      say "$t: passed"
    fi
    continue
  fi
  skipped=$(grep -cE '^\[  SKIPPED \] .* \([0-9]+ ms\)$' "$work_dir/$t.log")
  passed=$(sed -n 's/^\[  PASSED  \] \([0-9]*\) tests\{0,1\}\..*/\1/p' "$work_dir/$t.log" | tail -n 1)
  if [ "$rc" != 0 ]; then
    say "$t: FAILED (exit status $rc)"
    fail=1
  elif [ "$skipped" -gt 0 ] && [ $allow_skips -eq 0 ]; then
    say "$t: $skipped test(s) skipped inside the VM, where everything must run:"
    grep -E '^\[  SKIPPED \] .* \([0-9]+ ms\)$' "$work_dir/$t.log" | sed 's/^/    /' >&2
    fail=1
  else
    say "$t: passed${passed:+ ($passed tests)}"
  fi
done
if [ $fail -eq 0 ]; then
  say "PASSED"
  exit 0
fi
if [ $temp_work -eq 1 ]; then
  say "FAILED (console output above; --keep or --work-dir keeps the log)"
else
  say "FAILED (console log: $log)"
fi
exit 1
