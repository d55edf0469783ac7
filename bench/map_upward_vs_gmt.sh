#!/usr/bin/env bash
# `magvis map upward` against GMT `grdfft -C` (upward continuation), both as
# whole processes on the same grid: wall time and peak resident memory from
# /usr/bin/time -v, medians over alternating repetitions, and the ratios
# magvis / GMT. Also times `magvis map info` on the same map and compares the
# two continued grids.
#
#   bench/map_upward_vs_gmt.sh [SIZE [REPS]]
#     SIZE  nodes a side of the square test grid (default 4096), 100 m apart
#     REPS  timed repetitions of each command (default 5)
#   environment:
#     MAGVIS  the magvis binary (default: build/apps/magvis/magvis of this tree)
#     BASELINE  another magvis binary (e.g. a build of an older commit) whose
#             `map upward` and `map info` are timed in the same rounds
#     DZ      continuation height [m] (default 500)
#     KEEP=1  keep the temporary folder (printed)
#
# The grid is a seeded `magvis map synth` map (HDF5, doubles). GMT gets the
# same values as its own native grid: raw doubles out of the HDF5 file
# (gdal_translate -of ENVI), then `gmt xyz2grd` to a GMT netCDF grid (32-bit
# floats, netCDF-4 deflate, GMT's defaults) on a Cartesian 100 m grid, the
# spacing magvis uses (metres at the map's centre latitude). Both run with
# their default padding: magvis adds ceil(10·DZ/spacing) cells a side and
# rounds up to a 7-smooth size (a periodic linear ramp); GMT picks its own FFT
# size (printed; for a 4096² grid it is 4096², no extension or taper). GMT
# computes in 32-bit floats, magvis in doubles.
#
# Needs gmt and gdal_translate (Debian packages gmt, gdal-bin) and GNU time
# (/usr/bin/time, package time); without them it says so and exits 0.
set -euo pipefail

usage() {
  sed -n '2,28p' "$0" | sed 's/^# \{0,1\}//'
}
case "${1:-}" in
  -h | --help)
    usage
    exit 0
    ;;
esac

size="${1:-4096}"
reps="${2:-5}"
dz="${DZ:-500}"
spacing=100
if ! [[ "$size" =~ ^[0-9]+$ ]] || [ "$size" -lt 16 ]; then
  echo "map_upward_vs_gmt: SIZE must be an integer >= 16, got '$size'" >&2
  exit 2
fi
if ! [[ "$reps" =~ ^[0-9]+$ ]] || [ "$reps" -lt 1 ]; then
  echo "map_upward_vs_gmt: REPS must be a positive integer, got '$reps'" >&2
  exit 2
fi
if ! [[ "$dz" =~ ^[0-9]+([.][0-9]+)?$ ]]; then
  echo "map_upward_vs_gmt: DZ must be a non-negative number, got '$dz'" >&2
  exit 2
fi

for tool in gmt gdal_translate; do
  if ! command -v "$tool" > /dev/null 2>&1; then
    echo "map_upward_vs_gmt: skipped: '$tool' is not installed (apt-get install gmt gdal-bin)"
    exit 0
  fi
done
if [ ! -x /usr/bin/time ]; then
  echo "map_upward_vs_gmt: skipped: GNU time (/usr/bin/time) is not installed (apt-get install time)"
  exit 0
fi

root="$(cd "$(dirname "$0")/.." && pwd)"
magvis="${MAGVIS:-$root/build/apps/magvis/magvis}"
if [ ! -x "$magvis" ]; then
  echo "map_upward_vs_gmt: no magvis binary at $magvis (build it: cmake --build build --target magvis, or set MAGVIS)" >&2
  exit 2
fi
baseline="${BASELINE:-}"
if [ -n "$baseline" ] && [ ! -x "$baseline" ]; then
  echo "map_upward_vs_gmt: BASELINE=$baseline is not an executable" >&2
  exit 2
fi

work="$(mktemp -d "${TMPDIR:-/tmp}/magvis_upward_bench.XXXXXX")"
cleanup() {
  cd /
  if [ "${KEEP:-0}" = 1 ]; then
    echo "kept $work"
  else
    rm -rf "$work"
  fi
}
trap cleanup EXIT
cd "$work"  # GMT writes gmt.history (and gmt.conf) into the working folder

extent_m=$(((size - 1) * spacing))
extent_km="$(awk -v m="$extent_m" 'BEGIN { printf "%.3f", m / 1000 }')"
region="-R0/$extent_m/0/$extent_m -I$spacing"
threads_auto="$(nproc)"

echo "grid      ${size} x ${size} nodes, ${spacing} m apart (${extent_km} km a side), continued up ${dz} m"
echo "magvis    $magvis"
[ -n "$baseline" ] && echo "baseline  $baseline"
echo "gmt       $(gmt --version), $(gdal_translate --version | cut -d, -f1)"
echo "machine   $(nproc) hardware threads, $(uname -r)"

# --- the test map, and the same values as GMT's native grid ---------------
"$magvis" map synth --extent "$extent_km,$extent_km" --spacing "$spacing" --seed 1 -o "$work/map.h5" > /dev/null
gdal_translate -q -of ENVI -ot Float64 "HDF5:$work/map.h5://map" "$work/map.bin"
# shellcheck disable=SC2086
gmt xyz2grd "$work/map.bin" -ZBLd $region -G"$work/map.nc"
rm -f "$work/map.bin" "$work/map.hdr" "$work/map.bin.aux.xml"
echo "inputs    map.h5 $(du -m "$work/map.h5" | cut -f1) MB (float64), map.nc $(du -m "$work/map.nc" | cut -f1) MB (GMT nf: float32, deflated)"

# --- padding of each, with its defaults -----------------------------------
seven_smooth() {
  local m=$1 r p
  while :; do
    r=$m
    for p in 2 3 5 7; do
      while [ $((r % p)) -eq 0 ]; do r=$((r / p)); done
    done
    [ "$r" -eq 1 ] && break
    m=$((m + 1))
  done
  echo "$m"
}
pad_cells="$(awk -v dz="$dz" -v d="$spacing" 'BEGIN { c = 10 * dz / d; printf "%d", (c == int(c)) ? c : int(c) + 1 }')"
magvis_fft="$(seven_smooth $((size + 2 * pad_cells)))"
gmt_fft="$(gmt grdfft "$work/map.nc" -C"$dz" -G"$work/gmt_up.nc" -V 2>&1 |
  sed -n 's/.*FFT dimensions: *\([0-9]*\) x \([0-9]*\).*/\1 x \2/p' | head -1)"
echo "padding   magvis: ${pad_cells} cells a side (10 x ${dz} m / ${spacing} m), 7-smooth -> ${magvis_fft} x ${magvis_fft}," \
  "periodic linear ramp"
echo "          GMT:    FFT ${gmt_fft:-?} (rows x columns; GMT's default -N choice)"

# --- timing ----------------------------------------------------------------
# run LABEL CMD...: one run under /usr/bin/time -v; appends "wall rss_kb" to
# $work/LABEL.times.
run() {
  local label=$1
  shift
  if ! /usr/bin/time -v -o "$work/time.txt" "$@" > /dev/null 2> "$work/stderr.txt"; then
    echo "map_upward_vs_gmt: '$*' failed:" >&2
    cat "$work/stderr.txt" "$work/time.txt" >&2
    exit 1
  fi
  awk '
    /Elapsed \(wall clock\) time/ {
      n = split($NF, t, ":")
      s = 0
      for (i = 1; i <= n; ++i) s = s * 60 + t[i]
      wall = s
    }
    /Maximum resident set size/ { rss = $NF }
    END { printf "%.3f %d\n", wall, rss }
  ' "$work/time.txt" >> "$work/$label.times"
}

gmt_cmd=(gmt grdfft "$work/map.nc" -C"$dz" -G"$work/gmt_up.nc")
up_auto=("$magvis" map upward "$work/map.h5" "$work/up.h5" --dz "$dz")
up_one=("$magvis" map upward "$work/map.h5" "$work/up1.h5" --dz "$dz" --threads 1)
info=("$magvis" map info "$work/map.h5")
if [ -n "$baseline" ]; then
  base_up=("$baseline" map upward "$work/map.h5" "$work/base_up.h5" --dz "$dz")
  base_info=("$baseline" map info "$work/map.h5")
else
  base_up=(true)
  base_info=(true)
fi

# One untimed run of each (page cache, dynamic loader caches), then the timed
# rounds, the order reversed every other round.
"${gmt_cmd[@]}" > /dev/null
"${up_auto[@]}" > /dev/null
"${up_one[@]}" > /dev/null
"${info[@]}" > /dev/null
"${base_up[@]}" > /dev/null
"${base_info[@]}" > /dev/null
for ((k = 1; k <= reps; ++k)); do
  if ((k % 2 == 1)); then
    run gmt "${gmt_cmd[@]}"
    run up_auto "${up_auto[@]}"
    run up_one "${up_one[@]}"
    run info "${info[@]}"
    [ -n "$baseline" ] && run base_up "${base_up[@]}" && run base_info "${base_info[@]}"
  else
    [ -n "$baseline" ] && run base_info "${base_info[@]}" && run base_up "${base_up[@]}"
    run info "${info[@]}"
    run up_one "${up_one[@]}"
    run up_auto "${up_auto[@]}"
    run gmt "${gmt_cmd[@]}"
  fi
done

# median COLUMN FILE
median() {
  cut -d' ' -f"$1" "$2" | sort -g | awk '{ v[NR] = $1 } END { print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2 }'
}
gmt_wall="$(median 1 "$work/gmt.times")"
gmt_rss="$(median 2 "$work/gmt.times")"

echo
echo "medians of $reps runs each, whole processes (/usr/bin/time -v)"
printf '%-46s %9s %14s %11s %11s\n' "command" "wall [s]" "peak RSS [MB]" "wall/GMT" "RSS/GMT"
row() {
  local label=$1 name=$2 w r
  w="$(median 1 "$work/$label.times")"
  r="$(median 2 "$work/$label.times")"
  awk -v n="$name" -v w="$w" -v r="$r" -v gw="$gmt_wall" -v gr="$gmt_rss" -v ratio="$3" 'BEGIN {
    if (ratio) printf "%-46s %9.2f %14.1f %11.2f %11.2f\n", n, w, r / 1024, w / gw, r / gr
    else printf "%-46s %9.2f %14.1f %11s %11s\n", n, w, r / 1024, "-", "-"
  }'
}
row gmt "gmt grdfft -C$dz (float32)" 1
row up_auto "magvis map upward --dz $dz ($threads_auto threads, auto)" 1
row up_one "magvis map upward --dz $dz --threads 1" 1
row info "magvis map info" 0
if [ -n "$baseline" ]; then
  row base_up "baseline map upward --dz $dz" 1
  row base_info "baseline map info" 0
fi
echo "(MB = MiB; ratios of the medians)"

# --- the two results ---------------------------------------------------------
# As grids (GMT holds them in float32 inside, whatever the file type).
for g in up map; do
  gdal_translate -q -of ENVI -ot Float64 "HDF5:$work/$g.h5://map" "$work/$g.bin"
  # shellcheck disable=SC2086
  gmt xyz2grd "$work/$g.bin" -ZBLd $region -G"$work/${g}_grid.nc" -Ve
done
gmt grdmath "$work/up_grid.nc" "$work/gmt_up.nc" SUB = "$work/diff.nc"
gmt grdmath "$work/up_grid.nc" "$work/map_grid.nc" SUB = "$work/change.nc"
border=$((size / 10))
lo=$((border * spacing))
hi=$(((size - 1 - border) * spacing))
gmt grdcut "$work/diff.nc" -R"$lo/$hi/$lo/$hi" -G"$work/diff_in.nc"
gmt grdcut "$work/change.nc" -R"$lo/$hi/$lo/$hi" -G"$work/change_in.nc"
stats() { gmt grdinfo -C -L2 "$1" | awk '{ a = ($6 < 0 ? -$6 : $6); b = ($7 < 0 ? -$7 : $7); printf "%.4g %.4g", (a > b ? a : b), $14 }'; }
read -r d_max d_rms <<< "$(stats "$work/diff.nc")"
read -r di_max di_rms <<< "$(stats "$work/diff_in.nc")"
read -r c_max c_rms <<< "$(stats "$work/change_in.nc")"
echo
echo "magvis - GMT, continued grids (they differ by padding, edge treatment and GMT's float32):"
printf '  %-38s max |diff| %s nT, rms %s nT\n' "whole grid" "$d_max" "$d_rms"
printf '  %-38s max |diff| %s nT, rms %s nT\n' "interior (${border} nodes cut at each edge)" "$di_max" "$di_rms"
printf '  %-38s max %s nT, rms %s nT\n' "for scale, the change in the interior" "$c_max" "$c_rms"
