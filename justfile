# Lab recipes. Every recipe is a plain cargo/poulaine command: `just` is optional.

corpus := "../shared/data/c3d"

# The lab's walk database the db-add, synth, sweep and validate recipes use
# (`just db=lab.db validate`, or POULAINE_DB).
db := env_var_or_default("POULAINE_DB", "walks.db")

# The main job on the embedded default data: out/report.md.
default:
    cargo run -- pipeline -o out

# The pipeline on a lab's folder of captures.
pipeline DIR OUT="out":
    cargo run --release -- pipeline "{{DIR}}" -o "{{OUT}}"

# Add a folder of captures to the database (a new version; captures already in it skipped).
db-add DIR:
    cargo run --release -- db build "{{db}}" "{{DIR}}"

# Summarise a capture (add --json for scripts).
inspect FILE *ARGS:
    cargo run --release -- inspect "{{FILE}}" {{ARGS}}

# Rewrite a capture as standard Intel C3D (--storage float|int).
convert IN OUT *ARGS:
    cargo run --release -- convert "{{IN}}" "{{OUT}}" {{ARGS}}

# Fill the gaps of a capture or of a folder of captures (--report R.json, --self-test, ...).
fill IN OUT *ARGS:
    cargo run --release -- fill "{{IN}}" -o "{{OUT}}" {{ARGS}}

# Gap-filling accuracy and speed on the corpus's complete gait trials.
bench-fill:
    cargo run --release -- bench fill "{{corpus}}/c3d-org/sample_00/pyCGM2 lower limb CGM24 Walking01.c3d" "{{corpus}}/c3d-org/sample_03/gait-pig-nz.c3d"

# The same evaluation on any complete trials, with the peers (PredictMissingMarkers R1/R2, a cubic
# spline; numpy) scored on the same gaps: issue 20's table per trial.
bench-fill-peers +FILES:
    mkdir -p target
    cargo run --release -- bench fill --markerset auto --windows 20 --gaps-out target/fill-gaps.json {{FILES}} > /dev/null
    python3 tools/fill_peers.py target/fill-gaps.json --json target/fill-peers.json --markdown

# Captures as Parquet tables (trials, markers, events).
ingest OUT +INPUTS:
    cargo run -- ingest {{INPUTS}} -o "{{OUT}}"

# Poulaines per cycle as Parquet tables (trials, cycles, poulaines).
extract OUT +INPUTS:
    cargo run -- extract {{INPUTS}} -o "{{OUT}}"

# Build captures (files or folders) into a walk database, creating it if needed.
db-build DB +INPUTS:
    cargo run --release -- db build "{{DB}}" {{INPUTS}}

# db build over 100 synthetic subjects x 2 walks: time per stage, peak RSS, size.
bench-db:
    cargo build --release
    rm -rf target/bench-db && mkdir -p target/bench-db
    ./target/release/poulaine fixtures --out target/bench-db/c3d --subjects 100 --walks 2
    /usr/bin/time -v ./target/release/poulaine db build target/bench-db/db target/bench-db/c3d 2>&1 | grep -E "v0001|captures read|Elapsed|Maximum resident"
    du -sh target/bench-db/db

# Synthesise a walk from the database (e.g. just synth out/s3 --femur 479 --tibia 458 --step-length 477 --step-width 105 --posture-angles 22.2,-45.5).
synth OUT *ARGS:
    cargo run --release -- synth --db "{{db}}" -o "{{OUT}}" {{ARGS}}

# A grid of hypotheses (e.g. just sweep out/sweep --femur 479 --tibia 458 --step-length 500:1200:8 --step-width 60:160:5 --posture-angles 22.2,-45.5).
sweep OUT *ARGS:
    cargo run --release -- sweep --db "{{db}}" -o "{{OUT}}" {{ARGS}}

# Leave-one-out validation of the database (--json, --leave-subject-out, --keep-walk).
validate *ARGS:
    cargo run --release -- validate "{{db}}" {{ARGS}}

# Sweep speed: 1,000 hypotheses from the fixtures' database on every core.
bench-sweep:
    cargo run --release -- db build target/bench-sweep.db fixtures/walks
    cargo run --release -- bench sweep --db target/bench-sweep.db

# Inverse-kinematics speed on one core.
bench-ik:
    cargo run --release -- bench ik

# Install the interop readers and run every test.
test:
    python3 -m pip install -q -r tests/python-requirements.txt
    cargo test

# C3D read throughput over the public corpus (every non-empty file).
bench:
    cargo build --release
    find {{corpus}} -iname '*.c3d' -size +0 -print0 | xargs -0 ./target/release/poulaine bench read

# Fuzz the C3D reader (needs nightly and `cargo install cargo-fuzz`).
fuzz SECONDS="300":
    cargo +nightly fuzz run read_c3d -- -max_total_time={{SECONDS}}

# Regenerate the committed fixtures from the generator.
fixtures:
    POULAINE_UPDATE_FIXTURES=1 cargo test --test integration committed_

# Synthetic walking captures with ground truth (e.g. just walkers out/w --gaps --skeleton australopithecus).
walkers OUT *ARGS:
    cargo run --release -- fixtures --out "{{OUT}}" {{ARGS}}

# Formatting and lints, as before every commit.
lint:
    cargo fmt --check
    cargo clippy --all-targets -- -D warnings
