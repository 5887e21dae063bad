#!/usr/bin/env bash
# Benchmark (not a test): how the headless renderer (darksheet-egl-render) scales with the
# particle count N^3 and the image size, at full resolution and with level of detail.
# One run per (grid, image, LOD) of a Zel'dovich mesh made in-process; prints a markdown
# table (frame time, GPU passes, GPU memory and tiles, tets drawn per LOD level) to
# stdout, progress to stderr. Failing, timed-out and skipped combinations stay in the
# table as rows with a note. Builds nothing: build darksheet-egl-render first
# (Utilities/build.sh). --help lists the options; --quick is a dry run of a minute or two.
set -euo pipefail
export LC_ALL=C
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${DARKSHEET_BUILD_DIR:-$here/build}"
me="benchmark-scaling"
command_line="$(printf '%q ' "$0" "$@")"
command_line="${command_line% }"

usage()
{
  cat <<EOF
usage: Utilities/benchmark-scaling.sh [options]

Runs build/bin/darksheet-egl-render once per (grid, image size, LOD) and prints one
markdown table to stdout (progress goes to stderr).

  --grids "N ..."        particles per side, N^3 particles, 6 N^3 tets
                         (default "32 64 128 256")
  --sizes "WxH ..."      image sizes (default "256x256 512x512 1024x1024 1920x1080")
  --lods "PX ..."        LOD pixel error, 0 = full resolution (default "0 8")
  --k K                  k-buffer depth (default 16, the still-frame setting)
  --slices S             depth slices (default 64, the still-frame setting)
  --frames F             frames per run, the median is reported (default 3)
  --budget-mib MIB       GPU memory budget passed to the renderer, which tiles the
                         image to stay under it (default 512)
  --timeout S            wall-clock limit per run in seconds (default 300); a run
                         past it is killed and gets a "timed out" row
  --max-pixel-tets P     skip a combination when 6 N^3 tets x W x H pixels exceeds P
                         (default 4e12; 0 = never skip). Its row says "skipped
                         (estimated too slow on this machine)". On a 2-core
                         llvmpipe box (K 16, 64 slices, LOD 0, commit 9326394)
                         the median frame grew roughly as P^0.6: 1.3e10 (32^3 at
                         256^2) took 2.2 s, 1e11 (64^3 at 256^2) 7.6 s, so 4e12
                         is about a minute per frame; the default
                         grid then runs 32^3 and 64^3 at every size and 128^3 at
                         256^2 and 512^2 (extrapolated, not run: about 15 minutes). The estimate
                         ignores LOD, so it is pessimistic for LOD > 0. On a real
                         GPU pass --max-pixel-tets 0.
  --single-frame-above P render 1 frame instead of --frames when the pixel-tets
                         product exceeds P (default 1e12; 0 = never); the table's
                         frames column says how many were rendered
  --max-host-mib M       skip a combination whose estimated host memory (about
                         300 MiB + 20 bytes per tet + 16 bytes per pixel per K
                         layer, as measured with llvmpipe and the set-up pre-pass:
                         256^3 at 256^2 peaked at 1.8 GB) exceeds M (default 80%
                         of MemAvailable at start; 0 = never skip). The geometry
                         shader (darksheet-egl-render --geometry-shader) kept about 450 B per
                         drawn tet on llvmpipe, 45 GB at 256^3.
  --reduction R          time the on-screen path (Render() into a framebuffer, what
                         the VTK mapper runs) at 1/R resolution, as interactive
                         frames do (default 0: the offscreen RenderToImage path,
                         which also reports per-pass GPU times)
  --quick                dry run: grids "16 32", sizes "64x64 128x128" (explicit
                         --grids/--sizes still win)
  --output FILE.md       also write the header and table to FILE.md
  --bin PATH             renderer (default \$DARKSHEET_BUILD_DIR/bin/darksheet-egl-render,
                         DARKSHEET_BUILD_DIR defaulting to <repo>/build)
  -h, --help             this text

The rendered PNGs go to a temporary directory that is deleted at the end. Exit status:
0 when the table was printed (even with failed rows), 2 for bad options or a missing
renderer, 130/143 when interrupted (the rows so far are still printed).
EOF
}

die() { echo "$me: $*" >&2; exit 2; }

grids="" sizes="" lods="0 8" k=16 slices=64 frames=3 budget=512 run_timeout=300
max_pixel_tets=4e12 single_frame_above=1e12 max_host_mib="" quick=0 output="" reduction=0
bin="$build/bin/darksheet-egl-render"

while [ $# -gt 0 ]; do
  opt="$1"
  case "$opt" in
    -h|--help) usage; exit 0 ;;
    --quick) quick=1; shift; continue ;;
    --grids|--sizes|--lods|--k|--slices|--frames|--budget-mib|--timeout|--max-pixel-tets|\
    --single-frame-above|--max-host-mib|--output|--bin|--reduction)
      [ $# -ge 2 ] || die "$opt needs a value (--help lists the options)"
      value="$2"; shift 2 ;;
    *) die "unknown option '$opt' (--help lists the options)" ;;
  esac
  case "$opt" in
    --grids) grids="$value" ;;
    --sizes) sizes="$value" ;;
    --lods) lods="$value" ;;
    --k) k="$value" ;;
    --slices) slices="$value" ;;
    --frames) frames="$value" ;;
    --budget-mib) budget="$value" ;;
    --timeout) run_timeout="$value" ;;
    --max-pixel-tets) max_pixel_tets="$value" ;;
    --single-frame-above) single_frame_above="$value" ;;
    --max-host-mib) max_host_mib="$value" ;;
    --output) output="$value" ;;
    --bin) bin="$value" ;;
    --reduction) reduction="$value" ;;
  esac
done

if [ "$quick" = 1 ]; then
  grids="${grids:-16 32}"
  sizes="${sizes:-64x64 128x128}"
fi
grids="${grids:-32 64 128 256}"
sizes="${sizes:-256x256 512x512 1024x1024 1920x1080}"

if [ -z "$max_host_mib" ]; then
  max_host_mib=$(awk '/^MemAvailable:/ {printf "%d", $2 / 1024 * 0.8}' /proc/meminfo 2>/dev/null || true)
  max_host_mib="${max_host_mib:-0}"
fi

# Validation: numbers only, so that nothing odd reaches awk or the renderer.
number_re='^[0-9]+([.][0-9]+)?([eE][+]?[0-9]+)?$'
for g in $grids; do [[ "$g" =~ ^[0-9]+$ ]] && [ "$g" -ge 2 ] || die "--grids: '$g' is not an integer >= 2"; done
for s in $sizes; do [[ "$s" =~ ^[1-9][0-9]*x[1-9][0-9]*$ ]] || die "--sizes: '$s' is not WxH"; done
for l in $lods; do [[ "$l" =~ $number_re ]] || die "--lods: '$l' is not a number >= 0"; done
[ -n "${grids// /}" ] && [ -n "${sizes// /}" ] && [ -n "${lods// /}" ] || die "--grids, --sizes and --lods need at least one value each"
for pair in "k:$k" "slices:$slices" "frames:$frames" "timeout:$run_timeout"; do
  [[ "${pair#*:}" =~ ^[1-9][0-9]*$ ]] || die "--${pair%%:*}: '${pair#*:}' is not a positive integer"
done
[[ "$budget" =~ ^[0-9]+$ ]] || die "--budget-mib: '$budget' is not an integer"
[[ "$max_host_mib" =~ ^[0-9]+$ ]] || die "--max-host-mib: '$max_host_mib' is not an integer"
for pair in "max-pixel-tets:$max_pixel_tets" "single-frame-above:$single_frame_above"; do
  [[ "${pair#*:}" =~ $number_re ]] || die "--${pair%%:*}: '${pair#*:}' is not a number"
done
[ -x "$bin" ] || die "no renderer at $bin (build it with Utilities/build.sh, or pass --bin PATH)"
command -v timeout >/dev/null || die "needs timeout (coreutils)"
gnu_time=""
if [ -x /usr/bin/time ] && /usr/bin/time --version 2>&1 | grep -q GNU; then gnu_time=/usr/bin/time; fi

work="$(mktemp -d "${TMPDIR:-/tmp}/$me.XXXXXX")"
child=""
rows=()
gl_renderer=""

cleanup() { rm -rf "$work"; }
trap cleanup EXIT

# ---------------------------------------------------------------------------- helpers

gt() { awk -v a="$1" -v b="$2" 'BEGIN { exit !(a + 0 > b + 0) }'; }   # a > b, floats
sci() { awk -v a="$1" 'BEGIN { printf "%.2g", a }'; }                 # 4e+12 style
ms() { awk -v a="$1" 'BEGIN { printf "%.1f", a }'; }
md_escape() { local s="${1//|/\\|}"; s="${s//$'\n'/ }"; s="${s//$'\r'/}"; printf '%s' "${s:0:240}"; }

# One table row from its 13 cells.
add_row()
{
  local line="|" c
  for c in "$@"; do line+=" $c |"; done
  rows+=("$line")
}

# The error a failed run printed: the last line of ours that is not a progress line,
# else the last non-empty line, else the exit status.
error_message()
{
  local log="$1" rc="$2" msg
  msg=$(grep '^darksheet-egl-render: ' "$log" 2>/dev/null \
    | grep -Ev ' particles \(| ready in |: EGL device |frame\(s\) at |: last frame: |: wrote ' \
    | tail -n 1 | sed 's/^darksheet-egl-render: //' || true)
  [ -n "$msg" ] || msg=$(grep -v '^[[:space:]]*$' "$log" 2>/dev/null | tail -n 1 || true)
  if [ "$rc" -gt 128 ] && [ "$rc" -lt 160 ]; then
    local sig
    sig=$(kill -l $((rc - 128)) 2>/dev/null || echo "$((rc - 128))")
    msg="killed by SIG$sig${msg:+; last output: $msg}"
    [ "$sig" = KILL ] && msg="$msg (out of memory?)"
  fi
  [ -n "$msg" ] || msg="exit status $rc"
  printf '%s' "$msg"
}

print_table()
{
  local interrupted="${1:-}"
  local cpu mem rev renderer_line caveat
  cpu=$(awk -F': ' '/^model name/ {print $2; exit}' /proc/cpuinfo 2>/dev/null || true)
  mem=$(awk '/^MemTotal:/ {printf "%.1f GiB", $2 / 1048576}' /proc/meminfo 2>/dev/null || true)
  rev=$(git -C "$here" rev-parse --short HEAD 2>/dev/null || echo unknown)
  if [ -n "$(git -C "$here" status --porcelain --untracked-files=no 2>/dev/null || true)" ]; then
    rev="$rev + uncommitted changes"
  fi
  renderer_line="${gl_renderer:-unknown (no run got as far as EGL)}"
  {
    echo "## darksheet-egl-render scaling: frame time and GPU memory against N^3 and image size"
    echo
    echo "- date: $(date -u '+%Y-%m-%d %H:%M:%S UTC')"
    echo "- machine: $(uname -srm), $(nproc) core(s) (nproc), CPU ${cpu:-unknown}, ${mem:-? GiB} RAM"
    echo "- GL: $(md_escape "$renderer_line")"
    echo "- renderer: \`$bin\` (built $(date -u -r "$bin" '+%Y-%m-%d %H:%M UTC' 2>/dev/null || echo '?')), source $rev"
    echo "- command: \`$command_line\`"
    echo "- settings: Zel'dovich mesh made in-process (renderer defaults: redshift 1), K = $k, $slices slices," \
      "GPU budget $budget MiB, image reduction $reduction (0: offscreen path), up to $frames frame(s) per run (1 above $(sci "$single_frame_above") pixel-tets)," \
      "timeout $run_timeout s per run, skip above $(sci "$max_pixel_tets") pixel-tets or ${max_host_mib} MiB estimated host memory (0 = no limit)"
    case "$renderer_line" in
      *llvmpipe*|*softpipe*|*swrast*|*SWR*|*lavapipe*)
        caveat="**Caveat:** the GL renderer is Mesa's CPU rasteriser (llvmpipe) on $(nproc) core(s), so these are not GPU numbers: the times show how the work scales, not how fast a GPU is, and \"GPU MiB\" is host memory here." ;;
      unknown*) caveat="**Caveat:** no run reached EGL, so the GL renderer is unknown." ;;
      *) caveat="" ;;
    esac
    [ -n "$caveat" ] && { echo; echo "$caveat"; }
    echo
    echo "Columns: \"GPU MiB\" and \"tiles\" as the renderer reports them (it tiles the image to stay under the budget);" \
      "pass times are of the last frame; \"tets drawn\" is per LOD level, finest first, summed over tiles," \
      "with the share drawn from coarse levels; pixel-tets = 6 N^3 x W x H."
    [ -n "$interrupted" ] && { echo; echo "**Interrupted** ($interrupted): the table stops at the run that was going on."; }
    echo
    echo "| N³ | tets | image | LOD px | tiles | GPU MiB | median frame ms | frames | depth-range ms | k-buffer ms | resolve ms | tets drawn (per level) | note |"
    echo "|---:|---:|:---|---:|---:|---:|---:|---:|---:|---:|---:|:---|:---|"
    local r
    for r in "${rows[@]}"; do echo "$r"; done
  } > "$work/table.md"
  cat "$work/table.md"
  if [ -n "$output" ]; then
    cp "$work/table.md" "$output" || echo "$me: could not write $output" >&2
  fi
}

on_signal()
{
  local name="$1" code="$2"
  trap - INT TERM
  if [ -n "$child" ]; then kill -TERM "$child" 2>/dev/null || true; wait "$child" 2>/dev/null || true; fi
  echo "$me: interrupted (SIG$name); printing the rows so far" >&2
  print_table "SIG$name"
  exit "$code"
}
trap 'on_signal INT 130' INT
trap 'on_signal TERM 143' TERM

# ---------------------------------------------------------------------------- runs

combos=0
for g in $grids; do for s in $sizes; do for l in $lods; do combos=$((combos + 1)); done; done; done
index=0
started=$(date +%s)

for g in $grids; do
  tets=$((6 * g * g * g))
  for s in $sizes; do
    w="${s%x*}" h="${s#*x}"
    pixel_tets=$(awk -v t="$tets" -v w="$w" -v h="$h" 'BEGIN { printf "%.0f", t * w * h }')
    host_mib=$(awk -v t="$tets" -v w="$w" -v h="$h" -v k="$k" \
      'BEGIN { printf "%d", 300 + (t * 20 + w * h * k * 16) / 1048576 }')
    for l in $lods; do
      index=$((index + 1))
      label="[$index/$combos] ${g}^3, ${w}x${h}, LOD $l px"
      if [ "$max_pixel_tets" != 0 ] && gt "$pixel_tets" "$max_pixel_tets"; then
        note="skipped (estimated too slow on this machine: $(sci "$pixel_tets") pixel-tets > --max-pixel-tets $(sci "$max_pixel_tets"))"
        echo "$me: $label: $note" >&2
        add_row "$g³" "$tets" "${w}×${h}" "$l" "" "" "" "" "" "" "" "" "$note"
        continue
      fi
      if [ "$max_host_mib" != 0 ] && [ "$host_mib" -gt "$max_host_mib" ]; then
        note="skipped (estimated ~$host_mib MiB host memory > --max-host-mib $max_host_mib)"
        echo "$me: $label: $note" >&2
        add_row "$g³" "$tets" "${w}×${h}" "$l" "" "" "" "" "" "" "" "" "$note"
        continue
      fi
      run_frames="$frames"
      notes=()
      if [ "$single_frame_above" != 0 ] && [ "$frames" -gt 1 ] && gt "$pixel_tets" "$single_frame_above"; then
        run_frames=1
        notes+=("1 frame, not $frames: $(sci "$pixel_tets") pixel-tets > $(sci "$single_frame_above")")
      fi
      log="$work/run-$index.log"
      rss_file="$work/run-$index.rss"
      png="$work/run-$index.png"
      args=(--grid "$g" --size "$w" "$h" --k "$k" --slices "$slices" --lod "$l"
        --frames "$run_frames" --budget-mib "$budget" --output "$png")
      if [ "$reduction" != 0 ]; then
        args+=(--reduction "$reduction")
      fi
      echo "$me: $label, $run_frames frame(s) ..." >&2
      t0=$(date +%s.%N)
      # In the background and waited for, so that Ctrl-C reaches the trap (timeout puts
      # the renderer in a process group of its own, out of reach of the terminal).
      if [ -n "$gnu_time" ]; then
        timeout -k 10 "$run_timeout" "$gnu_time" -o "$rss_file" -f '%M' "$bin" "${args[@]}" >"$log" 2>&1 &
      else
        timeout -k 10 "$run_timeout" "$bin" "${args[@]}" >"$log" 2>&1 &
      fi
      child=$!
      rc=0
      wait "$child" || rc=$?
      child=""
      t1=$(date +%s.%N)
      wall=$(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.1f", b - a }')
      rm -f "$png"
      text="$(cat "$log")"

      if [ -z "$gl_renderer" ] && [[ "$text" =~ darksheet-egl-render:\ (EGL\ device[^$'\n']*) ]]; then
        gl_renderer="${BASH_REMATCH[1]}"
      fi
      ready="" tiles="" gpu="" median="" nframes="" depth="" kbuf="" resolve="" drawn=""
      reported_tets="$tets"
      [[ "$text" =~ \(([0-9]+)\ tets\)\ ready\ in\ ([0-9.eE+-]+)\ s ]] && { reported_tets="${BASH_REMATCH[1]}"; ready="${BASH_REMATCH[2]}"; }
      frame_line=$(grep -m1 'frame(s) at ' "$log" || true)
      last_line=$(grep -m1 'last frame:' "$log" || true)
      [[ "$frame_line" =~ ([0-9]+)\ frame\(s\)\ at ]] && nframes="${BASH_REMATCH[1]}"
      [[ "$frame_line" =~ ([0-9]+)\ tile\(s\) ]] && tiles="${BASH_REMATCH[1]}"
      [[ "$frame_line" =~ ([0-9]+)\ MiB ]] && gpu="${BASH_REMATCH[1]}"
      [[ "$frame_line" =~ median\ ([0-9.eE+-]+)\ ms ]] && median="$(ms "${BASH_REMATCH[1]}")"
      [[ "$last_line" =~ depth\ range\ ([0-9.eE+-]+) ]] && depth="$(ms "${BASH_REMATCH[1]}")"
      [[ "$last_line" =~ k-buffer\ ([0-9.eE+-]+) ]] && kbuf="$(ms "${BASH_REMATCH[1]}")"
      [[ "$last_line" =~ resolve\ ([0-9.eE+-]+) ]] && resolve="$(ms "${BASH_REMATCH[1]}")"
      if [[ "$last_line" =~ tets\ drawn\ per\ level\ ([0-9]+(\ [0-9]+)*) ]]; then
        levels="${BASH_REMATCH[1]}"
        drawn="$levels ($(echo "$levels" | awk '{ t = 0; c = 0; for (i = 1; i <= NF; ++i) { t += $i; if (i > 1) c += $i }
          if (t == 0) print "none drawn"; else printf "%.0f%% coarse\n", 100 * c / t }'))"
      fi
      rss=""
      [ -f "$rss_file" ] && rss=$(grep -E '^[0-9]+$' "$rss_file" | tail -n 1 || true)

      if [ "$rc" = 124 ] || { [ "$rc" = 137 ] && gt "$wall" "$((run_timeout - 1))"; }; then
        notes=("timed out after $run_timeout s" "${notes[@]}")
      elif [ "$rc" != 0 ]; then
        notes=("failed: $(error_message "$log" "$rc")" "${notes[@]}")
      elif [ -z "$median" ]; then
        notes=("ran, but no \"median ... ms\" in its output (format changed?)" "${notes[@]}")
      else
        missing=()
        [ -n "$tiles" ] || missing+=(tiles)
        [ -n "$gpu" ] || missing+=(MiB)
        [ -n "$depth" ] || missing+=("depth range")
        [ -n "$kbuf" ] || missing+=(k-buffer)
        [ -n "$resolve" ] || missing+=(resolve)
        [ -n "$drawn" ] || missing+=("tets drawn")
        if [ ${#missing[@]} -gt 0 ]; then
          notes+=("not found in the output: $(IFS=,; echo "${missing[*]}")")
        fi
      fi
      extra="wall ${wall} s"
      [ -n "$ready" ] && extra="mesh $(awk -v a="$ready" 'BEGIN { printf "%.2g", a }') s, $extra"
      [ -n "$rss" ] && extra="$extra, peak RSS $((rss / 1024)) MiB"
      notes+=("$extra")
      note=""
      for n in "${notes[@]}"; do note+="${note:+; }$n"; done
      note="$(md_escape "$note")"
      [ -n "$nframes" ] || nframes="$run_frames"
      add_row "$g³" "$reported_tets" "${w}×${h}" "$l" "$tiles" "$gpu" "$median" "$nframes" \
        "$depth" "$kbuf" "$resolve" "$drawn" "$note"
      echo "$me: $label: ${median:-?} ms median, ${tiles:-?} tile(s), ${gpu:-?} MiB; ${note}" >&2
    done
  done
done

echo "$me: $combos combination(s) in $(( $(date +%s) - started )) s" >&2
print_table
