//! The command line as a user runs it.

use crate::{common, docs};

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
        "keys on ",
        "morph targets (a basis)",
        "in playback (linear, at 240 Hz and between keys): paper stretch",
        "2330 vertices",
        &format!("{bytes} bytes"),
        "paper edge error",
        "face edge error",
        "lowest point",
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
        "default: 31 over one second; 2 to 10000",
        "default: 30; 0.001 to 1000",
        "default: 24x36; each 1 to 4096",
        "default: 0.108x0.175",
        "each 1 mm to 10 m",
        "[default: linear]",
        "[default: 1e-3; 1e-6 to 0.1]",
        "[default: 240; 1 to 9999]",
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
        (vec!["--max-error", "0"], "--max-error: must be"),
        (
            vec!["--max-targets", "0"],
            "--max-targets: must be 1 to 9999 (got 0)",
        ),
        (
            vec!["--duration", "0"],
            "--duration: must be a number of seconds from 0.001",
        ),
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

/// The bytes `pagecurl export -o NAME ARGS…` writes.
fn export_bytes(args: &[&str]) -> Vec<u8> {
    let dir = temp_dir();
    let mut full = vec!["export", "-o", "page.glb", "--frames", "3", "--grid", "2x3"];
    full.extend(args);
    let (status, _, stderr) = run(&full, dir.path());
    assert!(status.success(), "{args:?}: {stderr}");
    std::fs::read(dir.path().join("page.glb")).unwrap()
}

#[test]
fn lengths_take_units_as_people_write_them() {
    // A thickness with a unit is the same as the bare millimetres.
    let thick = export_bytes(&["--thickness", "1.5"]);
    for same in ["1.5mm", "1.5 mm", "1500um", "0.15cm", "1.5MM"] {
        assert!(
            export_bytes(&["--thickness", same]) == thick,
            "--thickness {same}"
        );
    }
    // 1.5 m is far over the 10 mm limit: refused, not read as millimetres.
    let dir = temp_dir();
    let (status, _, stderr) = run(&["export", "-o", "p.glb", "--thickness", "1.5m"], dir.path());
    assert_eq!(status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("(got 1500 mm)"), "{stderr}");
    // A unit after the pair applies to both sides; paper names in any case.
    let a5 = export_bytes(&["--paper", "a5"]);
    for same in [
        vec!["--size", "148x210mm"],
        vec!["--size", "148mmx210mm"],
        vec!["--size", "14.8x21cm"],
        vec!["--paper", "A5"],
    ] {
        assert!(export_bytes(&same) == a5, "{same:?}");
    }
    // A bare pair is still metres; inches as the presets hold them.
    assert!(export_bytes(&["--size", "0.148x0.210"]) == a5);
    assert!(export_bytes(&["--size", "6x9in"]) == export_bytes(&["--paper", "Trade"]));
}

#[test]
fn every_example_in_the_help_runs_as_written() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = temp_dir();
    // The files the examples name.
    for (from, to) in [
        ("fixtures/front.png", "p1.png"),
        ("fixtures/back.jpg", "p2.jpg"),
        ("fixtures/turn-example.toml", "my-turn.toml"),
    ] {
        std::fs::copy(root.join(from), dir.path().join(to)).unwrap();
    }
    let mut examples = Vec::new();
    for help in [
        &["--help"][..],
        &["export", "--help"],
        &["preview", "--help"],
        &["inspect", "--help"],
    ] {
        let (status, stdout, _) = run(help, dir.path());
        assert!(status.success());
        let found: Vec<String> = stdout
            .lines()
            .filter_map(|l| l.strip_prefix("  pagecurl "))
            .map(|l| l.split("   ").next().unwrap().trim().to_owned())
            .collect();
        assert!(found.len() >= 2, "{help:?} has no examples:\n{stdout}");
        examples.extend(found);
    }
    // Exports first, so that the inspect examples find their files.
    examples.sort_by_key(|e| e.starts_with("inspect"));
    for example in &examples {
        let args: Vec<&str> = example.split_whitespace().collect();
        let (status, _, stderr) = run(&args, dir.path());
        assert!(status.success(), "pagecurl {example}: {stderr}");
    }
}

/// Each `<!-- summary: ARGS -->` line of `text`, with the line after the fenced block's opening:
/// the arguments and the line `pagecurl ARGS` is said to print.
fn summaries(page: &std::path::Path, text: &str) -> Vec<(Vec<String>, String)> {
    let lines: Vec<&str> = text.lines().collect();
    let mut found = Vec::new();
    for (i, line) in lines.iter().enumerate() {
        let Some(args) = line
            .strip_prefix("<!-- summary: ")
            .and_then(|l| l.strip_suffix(" -->"))
        else {
            continue;
        };
        assert_eq!(
            lines.get(i + 1),
            Some(&"```"),
            "{}: a fenced block after {line}",
            page.display()
        );
        let args = args.split_whitespace().map(str::to_owned).collect();
        found.push((args, lines[i + 2].to_owned()));
    }
    found
}

/// What is wrong with a summary line: nothing when `pagecurl ARGS`, run in an empty folder,
/// succeeds and prints `expected`.
fn summary_problem(args: &[String], expected: &str) -> Option<String> {
    let dir = temp_dir();
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let (status, stdout, stderr) = run(&args, dir.path());
    if !status.success() {
        return Some(format!("pagecurl {}: {stderr}", args.join(" ")));
    }
    (stdout.trim_end() != expected).then(|| {
        format!(
            "pagecurl {} prints\n  {}\nnot\n  {expected}",
            args.join(" "),
            stdout.trim_end()
        )
    })
}

#[test]
fn the_summary_lines_in_the_docs_are_what_the_binary_prints() {
    // Each `<!-- summary: ARGS -->` on a page of the documentation is followed by a fenced
    // block holding the line `pagecurl ARGS` prints.
    let mut problems = Vec::new();
    let mut checked = 0;
    for (page, text) in docs::pages() {
        for (args, expected) in summaries(&page, &text) {
            problems.extend(summary_problem(&args, &expected).map(|p| format!("{}: {p}", page.display())));
            checked += 1;
        }
    }
    assert!(checked >= 2, "only {checked} summary lines in the docs");
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn a_summary_line_that_is_not_printed_is_caught() {
    let page = std::path::Path::new("page.md");
    let text = "<!-- summary: export -o page.glb --frames 3 -->\n```\nwrote page.glb\n```\n";
    let found = summaries(page, text);
    assert_eq!(found.len(), 1);
    let (args, expected) = &found[0];
    let problem = summary_problem(args, expected).expect("a wrong line is caught");
    assert!(problem.contains("prints"), "{problem}");
}

#[test]
fn every_pagecurl_command_in_the_docs_runs_as_written() {
    // The lines of the `sh` blocks of every page of the documentation (the README first,
    // then `docs/` by name) that start with `pagecurl`, run from the repository (so that
    // `fixtures/…` resolves) with their outputs sent to a temporary folder: each must succeed.
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut in_sh = false;
    let mut commands = Vec::new();
    for line in docs::pages().iter().flat_map(|(_, text)| text.lines()) {
        if line.starts_with("```") {
            in_sh = line == "```sh";
            continue;
        }
        if in_sh && let Some(rest) = line.strip_prefix("pagecurl ") {
            let command = rest.split('#').next().unwrap().trim().to_owned();
            commands.push(command);
        }
    }
    assert!(commands.len() >= 10, "{commands:?}");
    let dir = temp_dir();
    for command in &commands {
        let mut args: Vec<String> = command.split_whitespace().map(str::to_owned).collect();
        // Outputs (and the file `inspect` reads) go to the temporary folder.
        for i in 0..args.len() {
            let names_a_file = (i > 0 && args[i - 1] == "-o") || (args[0] == "inspect" && i == 1);
            if names_a_file {
                args[i] = dir.path().join(&args[i]).to_str().unwrap().to_owned();
            }
        }
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let (status, _, stderr) = run(&args, root);
        assert!(status.success(), "pagecurl {command}: {stderr}");
    }
}

#[test]
fn the_kernel_variable_is_checked_and_every_path_writes_the_same_bytes() {
    // PAGECURL_KERNEL picks the kernel's instruction set: each path this CPU has writes the
    // same file, and a value that cannot be honoured is refused before anything is written.
    let dir = temp_dir();
    let export = |value: &str, name: &str| {
        std::process::Command::new(env!("CARGO_BIN_EXE_pagecurl"))
            .args(["export", "-q", "-o", name, "--frames", "5", "--grid", "9x13"])
            .current_dir(dir.path())
            .env("PAGECURL_KERNEL", value)
            .output()
            .expect("run pagecurl")
    };
    let auto = export("auto", "auto.glb");
    assert!(auto.status.success(), "{}", String::from_utf8_lossy(&auto.stderr));
    let want = std::fs::read(dir.path().join("auto.glb")).unwrap();
    for isa in pagecurl::kernel::Isa::ALL
        .into_iter()
        .filter(|isa| isa.available())
    {
        let name = format!("{isa}.glb");
        assert!(export(isa.name(), &name).status.success(), "{isa}");
        assert!(
            std::fs::read(dir.path().join(&name)).unwrap() == want,
            "{isa} differs"
        );
    }
    let wrong = export("sse9", "wrong.glb");
    let stderr = String::from_utf8_lossy(&wrong.stderr);
    assert_eq!(wrong.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("PAGECURL_KERNEL=\"sse9\" names no kernel path"),
        "{stderr}"
    );
    assert!(!dir.path().join("wrong.glb").exists());
    for isa in pagecurl::kernel::Isa::ALL
        .into_iter()
        .filter(|isa| !isa.available())
    {
        let refused = export(isa.name(), "refused.glb");
        assert_eq!(refused.status.code(), Some(2), "{isa}");
        assert!(
            String::from_utf8_lossy(&refused.stderr).contains("this CPU cannot run"),
            "{isa}"
        );
    }
}

#[test]
fn a_book_files_values_are_refused_as_the_command_line_refuses_them_after_the_files_name() {
    let dir = temp_dir();
    let cases: [(&str, &str, &[&str], i32, &str); 6] = [
        (
            "grid.toml",
            "grid = \"ax3\"\n",
            &[],
            3,
            "error: grid.toml: invalid value 'ax3' for '--grid <COLSxROWS>': columns must be a whole number from 1 to 4096 (got 'a')",
        ),
        (
            "open.toml",
            "open-at = 1.5\n",
            &[],
            3,
            "error: open.toml: invalid value '1.5' for '--open-at <PAGE>': invalid digit found in string",
        ),
        (
            "cover.toml",
            "cover = \"leather\"\n",
            &[],
            3,
            "error: cover.toml: invalid value 'leather' for '--cover <COVER>'",
        ),
        (
            "both.toml",
            "size = \"0.1x0.2\"\npaper = \"a5\"\n",
            &[],
            3,
            "error: both.toml: the argument '--paper <NAME>' cannot be used with '--size <WxH>'",
        ),
        (
            "flat.toml",
            "thickness = 0\n",
            &[],
            3,
            "error: flat.toml: --thickness: a book's leaves stack by the paper's thickness, so it cannot be 0: give 0.001 to 10 mm (0.1 mm is common paper)",
        ),
        // The command line's value takes the file's place, and is the command line's mistake.
        (
            "flat.toml",
            "thickness = 0\n",
            &["--thickness", "25"],
            2,
            "error: --thickness: must be 0 (no thickness) or 0.001 to 10 mm (got 25 mm)",
        ),
    ];
    for (name, text, extra, exit, says) in cases {
        std::fs::write(dir.path().join(name), text).unwrap();
        let mut args = vec!["book", "-o", "book.glb", name];
        args.extend(extra);
        let (status, stdout, stderr) = run(&args, dir.path());
        assert_eq!(status.code(), Some(exit), "{args:?}: {stderr}");
        assert_eq!(stderr.lines().next(), Some(says), "{args:?}");
        assert!(
            stdout.is_empty() && !dir.path().join("book.glb").exists(),
            "{args:?}"
        );
    }
}
