//! The command line as a user runs it.

mod common;

use common::{run, temp_dir};

#[test]
fn default_export_needs_no_options_and_prints_one_summary_line() {
    let dir = temp_dir();
    let (status, stdout, stderr) = run(&["export", "-o", "page.glb"], dir.path());
    assert!(status.success(), "{stderr}");
    let bytes = std::fs::metadata(dir.path().join("page.glb")).unwrap().len();
    let lines: Vec<&str> = stdout.lines().collect();
    assert_eq!(lines.len(), 1, "{stdout}");
    let line = lines[0];
    for part in [
        "(glb)",
        "31 frames",
        "1850 vertices",
        &format!("{bytes} bytes"),
        "max edge error",
        "min z",
    ] {
        assert!(line.contains(part), "summary lacks '{part}': {line}");
    }
}

#[test]
fn every_format_comes_from_the_extension() {
    let dir = temp_dir();
    for (name, made) in [("a.gltf", "a.bin"), ("b.obj", "b_0031.obj")] {
        let (status, stdout, stderr) = run(&["export", "-o", name], dir.path());
        assert!(status.success(), "{stderr}");
        assert!(dir.path().join(made).is_file(), "{name}: {stdout}");
    }
}

#[test]
fn help_gives_every_default_and_range() {
    let (status, stdout, _) = run(&["export", "--help"], std::path::Path::new("."));
    assert!(status.success());
    for part in [
        "default: 31; 2 to 10000",
        "default: 30; 0.001 to 1000",
        "default: 24x36; each 1 to 4096",
        "default: 0.108x0.175",
        "each 1 mm to 10 m",
        "[default: linear]",
        "[default: flat]",
        "Exit status",
    ] {
        assert!(stdout.contains(part), "help lacks '{part}':\n{stdout}");
    }
}

#[test]
fn a_bad_option_is_named_with_its_range_and_writes_nothing() {
    let dir = temp_dir();
    for (args, expect) in [
        (vec!["--frames", "1"], "--frames: must be 2 to 10000 (got 1)"),
        (vec!["--fps", "0"], "--fps: must be 0.001 to 1000 (got 0)"),
        (vec!["--grid", "0x5"], "--grid: columns must be 1 to 4096 (got 0)"),
        (
            vec!["--size", "0.1x-2"],
            "--size: page height must be 0.001 to 10 m (got -2 m)",
        ),
    ] {
        let mut full = vec!["export", "-o", "page.glb"];
        full.extend(&args);
        let (status, _, stderr) = run(&full, dir.path());
        assert_eq!(status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(expect), "{args:?}: {stderr}");
        assert_eq!(
            std::fs::read_dir(dir.path()).unwrap().count(),
            0,
            "{args:?} left files behind"
        );
    }
}
