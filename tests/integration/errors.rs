//! Errors through the binary: a file that does not load gives one message
//! naming it, with its cause (the operating system's or the JSON parser's
//! words) printed once, although `poulaine` prints an error's whole chain.

use std::path::Path;
use std::process::Output;

use crate::common::{assert_fails_naming, poulaine, root, s, tmp};

/// The operating system's words for reading `path`, which is missing.
fn os_error(path: &Path) -> String {
    std::fs::read(path).unwrap_err().to_string()
}

/// Asserts that `o` failed with one line naming `file` once and holding
/// `cause` once; gives the line back.
fn once(o: &Output, file: &Path, cause: &str) -> String {
    let err = assert_fails_naming(o, &[s(file), cause]);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert_eq!(err.matches(s(file)).count(), 1, "{err}");
    assert_eq!(err.matches(cause).count(), 1, "{err}");
    err
}

/// `poulaine synth` of the paper's subject 3 with `--species species`
/// (the species is loaded before the database is opened).
fn synth_with(species: &Path, out: &Path) -> Output {
    poulaine(&[
        "synth",
        "--db",
        s(&out.join("no-db")),
        "--femur",
        "479",
        "--tibia",
        "458",
        "--step-length",
        "477",
        "--step-width",
        "105",
        "--posture-angles",
        "22.2,-45.5",
        "-o",
        s(&out.join("synth")),
        "--species",
        s(species),
    ])
}

#[test]
fn a_species_file_that_does_not_load_is_named_with_its_cause_once() {
    let out = tmp("errors-species");
    std::fs::create_dir_all(&out).unwrap();
    let missing = out.join("missing.json");
    let err = once(&synth_with(&missing, &out), &missing, &os_error(&missing));
    assert!(
        err.contains("--species") && err.contains("cannot read"),
        "{err}"
    );

    let broken = out.join("broken.json");
    let text = "{\"name\": ";
    std::fs::write(&broken, text).unwrap();
    let json = serde_json::from_str::<serde_json::Value>(text)
        .unwrap_err()
        .to_string();
    let err = once(&synth_with(&broken, &out), &broken, &json);
    assert!(err.contains("not a species file"), "{err}");

    let bad = out.join("bad.json");
    let human = std::fs::read_to_string(root().join("species/human.json")).unwrap();
    std::fs::write(
        &bad,
        human.replace("\"knee_angle_r\": -5", "\"knee_angle_r\": 10"),
    )
    .unwrap();
    once(
        &synth_with(&bad, &out),
        &bad,
        "rest_deg.knee_angle_r: 10 is outside its limits [-140, 0]",
    );
    assert!(!out.join("synth").exists());
}

#[test]
fn a_marker_set_file_that_does_not_load_is_named_with_its_cause_once() {
    let out = tmp("errors-markerset");
    std::fs::create_dir_all(&out).unwrap();
    let input = root().join("fixtures/walks-gapped/S01_W1.c3d");
    let fill = |set: &Path| {
        poulaine(&[
            "fill",
            s(&input),
            "-o",
            s(&out.join("filled.c3d")),
            "--markerset",
            s(set),
        ])
    };
    let missing = out.join("missing.json");
    let err = once(&fill(&missing), &missing, &os_error(&missing));
    assert!(err.contains("--markerset") && err.contains("cannot read the marker set"));

    let bad = out.join("bad.json");
    let text = "{\"name\": 3}";
    std::fs::write(&bad, text).unwrap();
    let json = serde_json::from_str::<poulaine::markerset::MarkerSet>(text)
        .unwrap_err()
        .to_string();
    let err = once(&fill(&bad), &bad, &json);
    assert!(err.contains("not a marker set"), "{err}");
    assert!(!out.join("filled.c3d").exists());
}

#[test]
fn a_subject_sheet_that_does_not_load_is_named_with_its_line_or_cause_once() {
    let out = tmp("errors-subjects");
    std::fs::create_dir_all(&out).unwrap();
    let capture = root().join("fixtures/walks/S01_W1.c3d");
    let extract = |sheet: &Path| {
        poulaine(&[
            "extract",
            s(&capture),
            "-o",
            s(&out.join("extract")),
            "--subjects",
            s(sheet),
        ])
    };
    let missing = out.join("missing.csv");
    let err = once(&extract(&missing), &missing, &os_error(&missing));
    assert!(err.contains("cannot read the subject sheet"), "{err}");

    let bad = out.join("bad.csv");
    std::fs::write(&bad, "subject,knee_width_l_mm\nS01,0.105\n").unwrap();
    once(
        &extract(&bad),
        &bad,
        "line 2, knee_width_l_mm: 0.105 mm is outside 40 to 250 mm (the sheet's lengths are in mm, not m)",
    );
    assert!(!out.join("extract").exists());
}

/// A capture that cannot be read, through the commands that read one: the
/// file named once, the operating system's words once (they were printed
/// twice, as the C3D error's message and again as its source).
#[test]
fn a_capture_that_cannot_be_read_is_named_with_its_cause_once() {
    let out = tmp("errors-capture");
    std::fs::create_dir_all(&out).unwrap();
    let missing = out.join("missing.c3d");
    let cause = os_error(&missing);
    once(&poulaine(&["inspect", s(&missing)]), &missing, &cause);
    once(
        &poulaine(&["fill", s(&missing), "-o", s(&out.join("filled.c3d"))]),
        &missing,
        &cause,
    );
    once(
        &poulaine(&["extract", s(&missing), "-o", s(&out.join("x"))]),
        &missing,
        &cause,
    );
}
