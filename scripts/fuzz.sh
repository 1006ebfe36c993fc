#!/usr/bin/env bash
# Builds and runs the libFuzzer targets of the motion readers (clang only;
# not part of the CMake build):
#   core/io/bvh_reader_fuzz.cc  core/io/asf_amc_fuzz.cc
#   core/io/c3d_reader_fuzz.cc  core/io/trc_reader_fuzz.cc (TRC and CSV/TSV)
#   core/io/body_part_map_fuzz.cc (body-part map files)
#
#   scripts/fuzz.sh [TARGET...]          build, seed, run each for
#                                        $FUZZ_SECONDS (default 300) s
#   scripts/fuzz.sh --build-only         build all targets
#   FUZZ_SECONDS=60 scripts/fuzz.sh c3d_reader_fuzz
#
# Each target is compiled with -fsanitize=fuzzer,address,undefined (UB
# aborts) together with core/base and core/io sources minus tests, fuzzers and mains; objects
# are cached in $FUZZ_DIR (default build-fuzz/). Seed corpora come from the
# shared data ($MOTIONDB_DATA, else ../shared/data), cut to small sizes so
# mutations stay fast; findings land in $FUZZ_DIR/artifacts/TARGET/. Runs
# are sequential (one core), -rss_limit_mb=2048, a 10 s per-input timeout.
set -euo pipefail
cd "$(dirname "$0")/.."

FUZZ_DIR=${FUZZ_DIR:-build-fuzz}
SECONDS_PER_TARGET=${FUZZ_SECONDS:-300}
DATA=${MOTIONDB_DATA:-../shared/data}
CXX=${FUZZ_CXX:-clang++}
ALL_TARGETS=(bvh_reader_fuzz asf_amc_fuzz c3d_reader_fuzz trc_reader_fuzz
             body_part_map_fuzz)

if ! command -v "$CXX" >/dev/null 2>&1; then
  echo "fuzz.sh: $CXX not found (libFuzzer needs clang)" >&2
  exit 2
fi
EIGEN_INC=${EIGEN_INC:-$(pkg-config --cflags-only-I eigen3 2>/dev/null || echo -I/usr/include/eigen3)}
FLAGS=(-std=c++17 -O1 -g -fno-omit-frame-pointer
       -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
       -I. $EIGEN_INC)

build_only=0
targets=()
for arg in "$@"; do
  case "$arg" in
    --build-only) build_only=1 ;;
    -h|--help) sed -n '2,18p' "$0"; exit 0 ;;
    *) targets+=("$arg") ;;
  esac
done
[ ${#targets[@]} -eq 0 ] && targets=("${ALL_TARGETS[@]}")

mkdir -p "$FUZZ_DIR/obj"
objs=()
for src in core/base/*.cc core/io/*.cc; do
  case "$src" in *_test.cc|*_fuzz.cc|*_main.cc) continue ;; esac
  obj="$FUZZ_DIR/obj/$(basename "${src%.cc}").o"
  if [ ! -f "$obj" ] || [ "$src" -nt "$obj" ] ||
     [ -n "$(find core -name '*.h' -newer "$obj" -print -quit)" ]; then
    echo "fuzz.sh: compiling $src"
    "$CXX" "${FLAGS[@]}" -c "$src" -o "$obj"
  fi
  objs+=("$obj")
done
for t in "${ALL_TARGETS[@]}"; do
  bin="$FUZZ_DIR/$t"
  if [ ! -f "$bin" ] || [ "core/io/$t.cc" -nt "$bin" ] ||
     [ -n "$(find "$FUZZ_DIR/obj" -name '*.o' -newer "$bin" -print -quit)" ]; then
    echo "fuzz.sh: linking $bin"
    "$CXX" "${FLAGS[@]}" -fsanitize=fuzzer "core/io/$t.cc" "${objs[@]}" -o "$bin"
  fi
done
[ "$build_only" -eq 1 ] && exit 0

# Seed corpora: small files whole, big ones cut (text at a line boundary).
seed_text() {  # seed_text OUT_DIR PREFIX MAX_LINES FILE...
  local out=$1 prefix=$2 lines=$3; shift 3
  for f in "$@"; do
    [ -f "$f" ] || continue
    { printf '%s' "$prefix"; head -n "$lines" "$f"; } > "$out/$(basename "$f").seed"
  done
}
seed_dir() {
  local t=$1 dir="$FUZZ_DIR/corpus/$1"
  mkdir -p "$dir"
  [ -n "$(ls -A "$dir")" ] && return 0
  case "$t" in
    bvh_reader_fuzz)
      seed_text "$dir" "" 160 "$DATA"/cmu_bvh_bvh11_131/131_01.bvh \
        "$DATA"/cmu_bvh_bvh11_131/scaled_131_01.bvh ;;
    asf_amc_fuzz)
      for s in 10 118; do
        { cat "$DATA/cmu_asfamc_terryum/$s.asf"; printf '\0';
          head -n 100 "$DATA/cmu_asfamc_terryum/${s}_01.amc"; } > "$dir/${s}_01.seed"
      done
      cp "$DATA/cmu_asfamc_terryum/10.asf" "$dir/10.asf.seed"
      { cat "$DATA/hdm05_parser_sample/HDM_dg.asf"; printf '\0';
        head -n 70 "$DATA/hdm05_parser_sample/HDM_dg_06-03_03_120.amc"; } > "$dir/hdm.seed"
      head -n 12 "$DATA/cmu_asfamc_terryum/10_01.amc" > "$dir/amc_head.seed" ;;
    c3d_reader_fuzz)
      for f in sample_16/basketball.c3d sample_27/kyowadengyo.c3d \
               sample_20/phasespace_sample.c3d sample_18/bad_parameter_section.c3d \
               sample_01/Eb015vr.c3d sample_01/Eb015si.c3d sample_02/dec_int.c3d \
               sample_13/Dance.c3d sample_24/MotionMonitorC3D.c3d; do
        head -c 24576 "$DATA/c3d_org_samples/$f" > "$dir/$(basename "$f").seed"
      done
      for f in FP_Type3.c3d Optotrak.c3d C3DRotationExample.c3d; do
        head -c 24576 "$DATA/ezc3d_testfiles/$f" > "$dir/$f.seed"
      done ;;
    trc_reader_fuzz)
      seed_text "$dir" T 12 "$DATA"/opensim_models/Rajagopal/ExpData/motion_capture_walk.trc \
        "$DATA"/opensim_models/Gait2354_Simbody/subject01_walk1.trc "$DATA"/pyomeca/markers.trc
      seed_text "$dir" C 12 "$DATA"/pyomeca/markers.csv \
        "$DATA"/kineticstoolkit/kinematics_tennis_serve.csv "$DATA"/mocaptoolbox/mcdemodata_walk1.tsv ;;
    body_part_map_fuzz)
      printf '# studio\nnone: *\nleft_arm: LSHO, LELB LWR*\nright_leg:RTOE\n' > "$dir/map.seed"
      printf 'left_arm: ArmL:*\nnone: Wheel?hair*\n' > "$dir/colon.seed" ;;
  esac
}

for t in "${targets[@]}"; do
  seed_dir "$t"
  mkdir -p "$FUZZ_DIR/artifacts/$t"
  max_len=16384
  [ "$t" = c3d_reader_fuzz ] && max_len=32768
  echo "fuzz.sh: running $t for ${SECONDS_PER_TARGET}s"
  "$FUZZ_DIR/$t" "$FUZZ_DIR/corpus/$t" -max_total_time="$SECONDS_PER_TARGET" \
    -max_len="$max_len" -rss_limit_mb=2048 -timeout=10 -print_final_stats=1 \
    -artifact_prefix="$FUZZ_DIR/artifacts/$t/"
done
