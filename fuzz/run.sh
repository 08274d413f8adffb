#!/usr/bin/env bash
# Runs one fuzz target for a while: fuzz/run.sh TARGET [SECONDS] [extra libFuzzer flags].
# Seeds fuzz/corpus/TARGET from fuzz/seeds/TARGET and the repository's own files (rig configs,
# drive-signal specs, the synthetic capture) on first use; findings land in fuzz/artifacts/.
set -euo pipefail
cd "$(dirname "$0")"
# cargo-fuzz passes -Z flags (sanitizer, coverage); stable rustc takes them with this.
export RUSTC_BOOTSTRAP=1
target="${1:?usage: fuzz/run.sh TARGET [SECONDS] [libFuzzer flags...]}"
seconds="${2:-60}"
shift $(( $# >= 2 ? 2 : 1 ))
corpus="corpus/$target"
mkdir -p "$corpus"

seed() { # seed NAME < content
    [ -e "$corpus/$1" ] || cat > "$corpus/$1"
}

if [ -z "$(ls -A "$corpus")" ]; then
    # Binary seeds kept in the repository (fuzz/seeds/TARGET/).
    if [ -d "seeds/$target" ]; then cp "seeds/$target"/* "$corpus"/; fi
    case "$target" in
    config_loader)
        for f in ../rig-configs/*.toml; do seed "$(basename "$f")" < "$f"; done ;;
    signal_spec)
        for f in ../drive-signals/*.toml; do seed "$(basename "$f")" < "$f"; done
        # The target's scratch folder holds x.csv and x.sbg.
        sed 's/hongze-synthetic.sbg/x.sbg/' ../drive-signals/hongze-synthetic-replay.toml |
            seed sbg.toml
        printf '[source]\nkind = "csv"\nfile = "x.csv"\n\n[[steps]]\nkind = "lowpass"\norder = 2\ncutoff_hz = 5\n\n[[steps]]\nkind = "time_scale"\nfactor = 2\n' |
            seed csv.toml ;;
    signal_csv)
        printf 'time_s,roll_deg,heave_mm\n0,1,5\n0.5,2,-5\n1,0,0\n' | seed ok.csv
        printf '# comment\ntime_s, pitch_rad\n\n10,0.01\n10.01,0.02\n10.02,0.03\n' | seed comment.csv
        printf 'time_s,sway_m,yaw_deg,surge_m\n0,0,0,0\n1e-3,1e-3,1e-1,2\n' | seed three.csv ;;
    sbg_decoder)
        # Chunk sizes 1 × 4096, then the first 8 KiB of the synthetic capture.
        { printf '\x00\x00\x10'; head -c 8192 ../drive-signals/hongze-synthetic.sbg; } | seed capture.bin ;;
    sbg_capture)
        # Besides seeds/sbg_capture/framed.bin (0.3 s of valid EKF_EULER and SHIP_MOTION
        # logs in the target's framed mode): roll and heave, 0.25 s gaps bridged, from 4 s
        # of the synthetic capture; roll from 1.5 s of it.
        { printf '\x05\x19'; head -c 40000 ../drive-signals/hongze-synthetic.sbg; } | seed four_s.bin
        { printf '\x01\x19'; head -c 15000 ../drive-signals/hongze-synthetic.sbg; } | seed roll.bin ;;
    modbus_response)
        # i16, holding, correct header and CRC: byte count 2, value 0x3E80.
        { printf '\x31\x01'; head -c 40 /dev/zero; printf '\x02\x3e\x80'; } | seed i16.bin
        # f32 CDAB, correct header and CRC: byte count 4, 1.0 V.
        { printf '\x36\x01'; head -c 40 /dev/zero; printf '\x04\x00\x00\x3f\x80'; } | seed f32.bin
        # An exception reply: function | 0x80, code 2.
        { printf '\x11\x01'; head -c 40 /dev/zero; printf '\x01\x83\x02'; } | seed exception.bin ;;
    esac
fi

dict=()
case "$target" in
config_loader | signal_spec) dict=(-dict=dict/toml.dict) ;;
signal_csv) dict=(-dict=dict/csv.dict) ;;
esac

exec cargo fuzz run "$target" "$corpus" -- -max_total_time="$seconds" -rss_limit_mb=2048 "${dict[@]}" "$@"
