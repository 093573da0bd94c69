//! Issue 19: every number README.md quotes from the committed `results/`
//! is the number there. Each quoted sentence is formatted here from the
//! results' JSON, with the README's rounding, and must appear in the README
//! verbatim (line breaks and spaces aside); a rerun that changes a number
//! fails this test until the README says the new one.

use std::fs;
use std::path::{Path, PathBuf};

use serde_json::Value;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// README.md with every run of white space one space, as it reads.
fn readme() -> String {
    let text = fs::read_to_string(root().join("README.md")).unwrap();
    text.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// The results the quoted numbers are read from: `GYROLAT_RESULTS` (a
/// fresh `reproduce --out DIR`, to check a branch before its results are
/// regenerated), else the committed `results/`.
fn results() -> PathBuf {
    std::env::var_os("GYROLAT_RESULTS").map_or_else(|| root().join("results"), PathBuf::from)
}

fn json(path: &str) -> Value {
    json_in(&results(), path)
}

fn json_in(dir: &Path, path: &str) -> Value {
    let p = dir.join(path);
    let text = fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    serde_json::from_str(&text).unwrap()
}

/// A dwell as the README writes it: to 100 s from 1000 s (with a thin
/// space of thousands, `11 400`), to 10 s below.
fn dwell(s: f64) -> String {
    if s >= 1000.0 {
        let h = (s / 100.0).round() as u64 * 100;
        format!("{} {:03}", h / 1000, h % 1000)
    } else {
        format!("{}", (s / 10.0).round() as u64 * 10)
    }
}

fn f(v: &Value, key: &str) -> f64 {
    v[key].as_f64().unwrap_or_else(|| panic!("{key} in {v}"))
}

fn assert_quoted(readme: &str, sentence: &str) {
    assert!(
        readme.contains(sentence),
        "README.md should say, from results/: \"{sentence}\""
    );
}

#[test]
fn dwell_numbers_are_the_results() {
    dwell_numbers_are(&results());
}

fn dwell_numbers_are(dir: &Path) {
    let d = json_in(dir, "dwell_tactical_fog/dwell.json");
    let s = d["summary"].as_array().unwrap();
    let by = |name: &str| s.iter().find(|e| e["estimator"] == name).unwrap();
    let (az, lat) = (by("eq7"), by("eq9"));
    assert!(
        az["dwell_for_target_s"].is_null(),
        "the README says (7) never reaches 0.1°"
    );
    let mc = &az["mc_at_optimum"];
    let r = readme();
    assert_quoted(
        &r,
        &format!(
            "azimuth (7) reaches its least σ = {:.3}° at {} s per position (Monte Carlo {:.3}° [{:.3}, {:.3}]) and never 0.1°",
            f(az, "first_order_min_std_deg"),
            dwell(f(az, "optimum_dwell_s")),
            f(mc, "mc_std_deg"),
            f(mc, "mc_std_lo_deg"),
            f(mc, "mc_std_hi_deg"),
        ),
    );
    assert_quoted(
        &r,
        &format!(
            "latitude (9) reaches 0.1° at {} s and its least σ = {:.3}° at {} s",
            dwell(f(lat, "dwell_for_target_s")),
            f(lat, "first_order_min_std_deg"),
            dwell(f(lat, "optimum_dwell_s")),
        ),
    );
    assert_quoted(
        &r,
        &format!(
            "({:.2}° at {} s and {:.2}° at {} s)",
            f(az, "first_order_min_rms_deg"),
            dwell(f(az, "rms_optimum_dwell_s")),
            f(lat, "first_order_min_rms_deg"),
            dwell(f(lat, "rms_optimum_dwell_s")),
        ),
    );
}

#[test]
fn sample_level_numbers_are_the_results() {
    sample_level_numbers_are(&results());
}

fn sample_level_numbers_are(dir: &Path) {
    let s = json_in(dir, "samples_tactical_fog/samples.json");
    let c = s["coefficients"].as_array().unwrap();
    let pct = |symbol: &str| {
        let e = c.iter().find(|x| x["symbol"] == symbol).unwrap();
        assert_eq!(e["determined"], true, "{e}");
        format!("{:+.2} %", 100.0 * f(e, "relative_error"))
    };
    assert_quoted(
        &readme(),
        &format!(
            "recovers ARW to {}, the Gauss–Markov bias instability's σ to {}, its correlation time to {} and rate random walk to {}",
            pct("N"),
            pct("GM"),
            pct("τc"),
            pct("K"),
        ),
    );
}

/// The formatting itself, so that a wrong rounding cannot pass unseen.
#[test]
fn dwell_rounding() {
    assert_eq!(dwell(11406.18), "11 400");
    assert_eq!(dwell(5783.19), "5 800");
    assert_eq!(dwell(13756.2), "13 800");
    assert_eq!(dwell(2338.5), "2 300");
    assert_eq!(dwell(815.9), "820");
    assert_eq!(dwell(1049.0), "1 000");
}

/// Issue 16 item 8: the README's section on choosing a scheme quotes the
/// committed scheme comparisons, and the order it states (the carousel
/// best for the azimuth, maytagging second) is the order in them.
#[test]
fn scheme_numbers_are_the_results() {
    scheme_numbers_are(&results());
}

fn scheme_numbers_are(dir: &Path) {
    let r = readme();
    let mut sentences = Vec::new();
    for preset in ["fog", "mems"] {
        let d = json_in(dir, &format!("schemes_tactical_{preset}/schemes.json"));
        let rows = d["rows"].as_array().unwrap();
        let row = |s: &str, e: &str| {
            rows.iter()
                .find(|x| x["scheme"] == s && x["estimator"] == e)
                .unwrap_or_else(|| panic!("{s} {e}"))
        };
        let med = |s: &str, e: &str| f(row(s, e), "expected_median_rms_deg");
        // Best azimuth row of each scheme, ranked.
        let mut best: Vec<(f64, &str)> = Vec::new();
        for x in rows.iter().filter(|x| x["quantity"] == "azimuth") {
            let s = x["scheme"].as_str().unwrap();
            let v = f(x, "expected_median_rms_deg");
            match best.iter_mut().find(|b| b.1 == s) {
                Some(b) => b.0 = b.0.min(v),
                None => best.push((v, s)),
            }
        }
        best.sort_by(|a, b| a.0.total_cmp(&b.0));
        assert_eq!((best[0].1, best[1].1), ("carousel", "maytag"), "{best:?}");
        let car = row("carousel", "carousel_az");
        let may = row("maytag", "two_pos_az");
        let turns = car["turns"].as_u64().unwrap();
        let flips = may["flips"].as_u64().unwrap();
        if preset == "fog" {
            let ring = row("ring", "lsq_az");
            sentences.push(format!(
                "Tactical FOG, azimuth: the carousel is best, `carousel_az` over {turns} turns at {} °/s with {:.3}° (median expected RMS; Monte Carlo RMS {:.3}° at A = 30°), then maytagging with {flips} flips at {:.3}°, the horizontal ring of {} positions (`lsq_az`) at {:.3}°, the two-position pair at {:.3}° and the paper's (7) at {:.3}°; latitude: the paper's six positions (`six_lat`) at {:.3}°, (9) at {:.3}°.",
                f(car, "rate_deg_s"),
                f(car, "expected_median_rms_deg"),
                f(car, "mc_rms_deg"),
                f(may, "expected_median_rms_deg"),
                ring["ring_positions"].as_u64().unwrap(),
                f(ring, "expected_median_rms_deg"),
                med("two_position", "two_pos_az"),
                med("paper4", "eq7"),
                med("paper6", "six_lat"),
                med("paper4", "eq9"),
            ));
        } else {
            let six = row("paper6", "six_lat");
            sentences.push(format!(
                "Tactical MEMS, azimuth: again the carousel first, {:.2}° ({turns} turns), and maytagging second, {:.2}° ({flips} flips); the two-position pair {:.2}°. Every latitude scheme expects about {:.1}° ({:.1}° in Monte Carlo at A = 30°, `six_lat`, mean error {:.1}°; first order, which linearises the systematic error, says {:.1}°): the assumed g-sensitivity of 10 °/h/g.",
                f(car, "expected_median_rms_deg"),
                f(may, "expected_median_rms_deg"),
                med("two_position", "two_pos_az"),
                f(six, "expected_median_rms_deg"),
                f(six, "mc_rms_deg"),
                f(six, "mc_mean_deg"),
                f(six, "first_order_rms_deg"),
            ));
        }
    }
    for s in &sentences {
        eprintln!("{s}");
    }
    for s in &sentences {
        assert_quoted(&r, s);
    }
}

#[test]
fn target_numbers_are_the_results() {
    target_numbers_are(&results());
}

/// The design to a target README quotes (issue 36): each scheme's time
/// from `results/schemes_target_tactical_fog/schemes.json`.
fn target_numbers_are(dir: &Path) {
    let d = json_in(dir, "schemes_target_tactical_fog/schemes.json");
    let rows = d["rows"].as_array().unwrap();
    let row = |s: &str, e: &str| {
        rows.iter()
            .find(|x| x["scheme"] == s && x["estimator"] == e)
            .unwrap_or_else(|| panic!("{s} {e}"))
    };
    let t = |s: &str, e: &str| f(row(s, e), "scan_s");
    let car = row("carousel", "carousel_az");
    let un = d["unreached"]
        .as_array()
        .unwrap()
        .iter()
        .find(|u| u["estimator"] == "eq9")
        .expect("eq9 unreached");
    let sentence = format!(
        "the carousel needs {:.0} s (`carousel_az`, {} turns at {:.1} °/s; Monte Carlo RMS {:.3}° at A = 30°), maytagging {:.0} s ({} flips), the horizontal ring {:.0} s and the two-position pair {:.0} s; latitude needs {:.0} s of the ring with up and down (`lsq_lat`), and the paper's (9) never reaches it (at best {:.3}° at {:.0} s, the least on the search's grid of halvings).",
        t("carousel", "carousel_az"),
        car["turns"].as_u64().unwrap(),
        f(car, "rate_deg_s"),
        f(car, "mc_rms_deg"),
        t("maytag", "two_pos_az"),
        row("maytag", "two_pos_az")["flips"].as_u64().unwrap(),
        t("ring", "lsq_az"),
        t("two_position", "two_pos_az"),
        t("ring_updown", "lsq_lat"),
        f(un, "best_rms_deg"),
        f(un, "at_s"),
    );
    eprintln!("{sentence}");
    assert_quoted(&readme(), &sentence);
}

/// Issue 25 item 6: the timing README gives for the main job is what the
/// committed manifests record (`wall_s`, and the threads they ran on).
/// Issue 35: read as committed (`git show HEAD:results/…`), not as the
/// work tree holds them, since the main job rewrites its manifests'
/// timings on every machine and README's two commands run in that order;
/// `GYROLAT_RESULTS` (a fresh run's folder) is read as it is, and without
/// git (an exported tree) the work tree is.
#[test]
fn timing_is_the_manifests() {
    let wall = |dir: &str| {
        let path = if dir.is_empty() {
            "manifest.json".to_string()
        } else {
            format!("{dir}/manifest.json")
        };
        let m = committed_json(&path);
        let run = if m["run"].is_object() { &m["run"] } else { &m };
        (f(run, "wall_s"), run["threads"].as_u64().unwrap())
    };
    let (fig, threads) = wall("");
    let sensor = wall("dwell_tactical_fog").0 + wall("samples_tactical_fog").0;
    let schemes = wall("schemes_tactical_fog").0
        + wall("schemes_tactical_mems").0
        + wall("schemes_target_tactical_fog").0;
    assert_quoted(
        &readme(),
        &format!(
            "it computed for {:.1} s: Fig. 2 for {fig:.1} s, the sensor studies for {sensor:.1} s and the scheme comparisons for {schemes:.1} s (each folder's `manifest.json`, `wall_s`, on {threads} threads)",
            fig + sensor + schemes
        ),
    );
}

/// `results/PATH` as committed at `HEAD` (see [`timing_is_the_manifests`]).
fn committed_json(path: &str) -> Value {
    if std::env::var_os("GYROLAT_RESULTS").is_some() {
        return json(path);
    }
    let shown = std::process::Command::new("git")
        .arg("-C")
        .arg(root())
        .args(["show", &format!("HEAD:results/{path}")])
        .output();
    match shown {
        Ok(o) if o.status.success() => {
            serde_json::from_slice(&o.stdout).unwrap_or_else(|e| panic!("HEAD:results/{path}: {e}"))
        }
        // No git, or not a clone: the files as they are.
        _ => json(path),
    }
}

/// README's command lines as written: every line of its code blocks and
/// every inline code span that runs gyrolat (`cargo run --release --`,
/// `gyrolat`, `./target/release/gyrolat`, `srun ./target/release/gyrolat`),
/// in README's order, as `gyrolat …`.
fn command_lines(md: &str) -> Vec<String> {
    use pulldown_cmark::{Event, Parser, Tag, TagEnd};
    let as_run = |line: &str| {
        let l = line.split_whitespace().collect::<Vec<_>>().join(" ");
        let l = l.strip_prefix("srun ").unwrap_or(&l).to_string();
        [
            "cargo run --release -- ",
            "./target/release/gyrolat ",
            "gyrolat ",
        ]
        .iter()
        .find_map(|p| l.strip_prefix(p))
        .map(|rest| format!("gyrolat {rest}"))
    };
    let mut out = Vec::new();
    let mut in_block = false;
    for e in Parser::new(md) {
        match e {
            Event::Start(Tag::CodeBlock(_)) => in_block = true,
            Event::End(TagEnd::CodeBlock) => in_block = false,
            Event::Text(t) if in_block => out.extend(t.lines().filter_map(as_run)),
            Event::Code(t) => out.extend(as_run(&t)),
            _ => {}
        }
    }
    out
}

/// A placeholder in a command line (`F`, `NAME|N`, `DIR`): no value to run.
fn placeholder(token: &str) -> bool {
    token.split('|').any(|t| {
        let t = t.trim_matches(|c| c == '"' || c == '\'');
        !t.is_empty() && t.chars().all(|c| c.is_ascii_uppercase() || c == '_')
    })
}

/// The runs of one README command line: its optional `[groups]` each added
/// with each of its alternatives (`--units deg-h|deg-s` gives one run per
/// unit), then the line without them (last, so that the files it writes are
/// the plain command's); alternatives outside a group (`bash|zsh|fish`) one
/// run each. A group with a placeholder is left out; a line whose base has
/// one is not run.
fn expand(line: &str) -> Vec<String> {
    let (mut base, mut groups, mut rest) = (String::new(), Vec::new(), line);
    while let Some(i) = rest.find('[') {
        let j = rest[i..].find(']').map_or(rest.len(), |j| i + j);
        base.push_str(&rest[..i]);
        groups.push(rest[i + 1..j].to_string());
        rest = &rest[(j + 1).min(rest.len())..];
    }
    base.push_str(rest);
    let base = base.split_whitespace().collect::<Vec<_>>().join(" ");
    if base.split(' ').any(placeholder) {
        return Vec::new();
    }
    let alternatives = |text: &str| -> Vec<String> {
        let tokens: Vec<&str> = text.split(' ').collect();
        match tokens.iter().position(|t| t.contains('|')) {
            None => vec![text.to_string()],
            Some(k) => tokens[k]
                .split('|')
                .map(|alt| {
                    let mut t = tokens.clone();
                    t[k] = alt;
                    t.join(" ")
                })
                .collect(),
        }
    };
    let mut runs = Vec::new();
    for g in groups.iter().filter(|g| !g.split(' ').any(placeholder)) {
        for alt in alternatives(g) {
            runs.push(format!("{base} {alt}"));
        }
    }
    runs.extend(alternatives(&base));
    runs
}

/// `run` made short where the command would be long: fewer trials, fewer
/// hours; a bare command name (an inline mention) is asked for its help.
fn made_short(run: &str) -> String {
    let words: Vec<&str> = run.split(' ').collect();
    if words.len() == 2 {
        return format!("{run} --help");
    }
    let has = |flag: &str| words.contains(&flag);
    let mut extra = Vec::new();
    match words[1] {
        "fig2" if !has("--trials") => extra.push("--trials 1000"),
        "sweep" | "point" | "dwell" | "schemes" if !has("--trials") => extra.push("--trials 200"),
        "samples" if !has("--hours") => extra.push("--hours 1 --scans 200"),
        _ => {}
    }
    if extra.is_empty() {
        run.to_string()
    } else {
        format!("{run} {}", extra.join(" "))
    }
}

/// Runs `line` with `sh` in `dir`, `gyrolat` on the PATH; its output.
fn sh(dir: &Path, path: &str, line: &str, env: &[(&str, String)]) -> std::process::Output {
    let mut c = std::process::Command::new("sh");
    c.arg("-c").arg(line).current_dir(dir).env("PATH", path);
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().unwrap()
}

fn success(line: &str, o: &std::process::Output) -> String {
    assert!(
        o.status.success(),
        "README's `{line}` exits {:?}: {}",
        o.status.code(),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Issue 25 item 6: README and behaviour agree. Every command line README
/// shows runs (short: fewer trials, `reproduce` on 1000 trials a cell, a
/// bare command name as `--help`) and exits 0, in README's order in one
/// folder, as a reader would run them; the inputs they take that README
/// makes elsewhere (a record, increments, a recorded scan) are made first.
/// What README says of their outputs is checked on them: the Slurm array
/// merged is the unsharded sweep byte for byte, `samples` on the plain
/// preset says the rate random walk is not determined, `dwell.json`
/// states its test, the quoted numbers are the fresh run's, and the fresh
/// `report.md` is a supplement under 1500 words that cites the paper.
#[test]
fn readme_command_lines_run() {
    let text = fs::read_to_string(root().join("README.md")).unwrap();
    let lines = command_lines(&text);
    assert!(lines.len() >= 15, "{lines:#?}");
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    let bin = dir.join("bin");
    fs::create_dir(&bin).unwrap();
    std::os::unix::fs::symlink(env!("CARGO_BIN_EXE_gyrolat"), bin.join("gyrolat")).unwrap();
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let none: &[(&str, String)] = &[];
    // The inputs of README's "Your own sensor".
    for make in [
        "gyrolat samples --preset tactical_fog --rate-hz 100 --hours 0.5 --scans 0 --write-record record.txt --out made",
        "gyrolat samples --preset tactical_fog --rate-hz 10 --hours 0.1 --scans 0 --write-scan scan.csv --out made",
    ] {
        success(make, &sh(dir, &path, make, none));
    }
    let increments: String = fs::read_to_string(dir.join("record.txt"))
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| format!("{:e}\n", l.trim().parse::<f64>().unwrap() / 100.0 / 3600.0))
        .collect();
    fs::write(dir.join("increments.txt"), increments).unwrap();
    let mut ran = 0;
    for line in &lines {
        for run in expand(line) {
            if run == "gyrolat reproduce" {
                for r in [
                    "gyrolat reproduce --dry-run --out fresh",
                    "gyrolat reproduce --trials 1000 --out fresh",
                ] {
                    success(r, &sh(dir, &path, r, none));
                }
                ran += 2;
                continue;
            }
            let short = made_short(&run);
            if short.contains("$SLURM_ARRAY_TASK_ID") {
                for task in 1..=16 {
                    let env = [
                        ("SLURM_ARRAY_TASK_ID", task.to_string()),
                        ("SLURM_ARRAY_TASK_MIN", "1".to_string()),
                        ("SLURM_ARRAY_TASK_COUNT", "16".to_string()),
                    ];
                    success(&short, &sh(dir, &path, &short, &env));
                }
                ran += 1;
                continue;
            }
            if short.starts_with("gyrolat merge") {
                fs::copy(dir.join("study/sweep.csv"), dir.join("unsharded.csv")).unwrap();
            }
            let out = success(&short, &sh(dir, &path, &short, none));
            ran += 1;
            if short.starts_with("gyrolat merge") {
                assert_eq!(
                    fs::read(dir.join("study/sweep.csv")).unwrap(),
                    fs::read(dir.join("unsharded.csv")).unwrap(),
                    "the merged shards are the unsharded sweep byte for byte"
                );
            }
            if short.starts_with("gyrolat samples --preset tactical_fog --rate-hz 1 --hours 1000") {
                let k = out
                    .lines()
                    .find(|l| l.contains("K rate random walk"))
                    .unwrap_or_else(|| panic!("{out}"));
                assert!(k.contains("no: not determined by the record"), "{k}");
            }
            if short.starts_with("gyrolat dwell") && short.contains("--out dwell/") {
                let d = json_in(&dir.join("dwell"), "dwell.json");
                assert!(d["first_order_test"]["z"].as_f64().is_some(), "{d}");
            }
        }
    }
    assert!(ran >= 25, "{ran} runs");
    // The fresh main job: the numbers README quotes (its sensor studies do
    // not depend on Fig. 2's trials) and the report.
    let fresh = dir.join("fresh");
    dwell_numbers_are(&fresh);
    sample_level_numbers_are(&fresh);
    scheme_numbers_are(&fresh);
    let report = fs::read_to_string(fresh.join("report.md")).unwrap();
    let body = gyrolat::io::report::body_words(&report);
    eprintln!(
        "report.md: {body} words before the appendices, {} in all",
        gyrolat::io::report::words(&report)
    );
    assert!(body < 1500, "report.md's body has {body} words");
    for want in [
        gyrolat::io::report::PAPER_TITLE_UK,
        gyrolat::io::report::PAPER_TITLE_EN,
        "Written by `gyrolat reproduce`",
        "`cargo run --release -- reproduce` regenerates it",
        "## 7. Beyond the paper",
        "## 8. Which scheme to build",
    ] {
        assert!(report.contains(want), "report.md lacks {want}");
    }
    assert!(!report.contains("```"), "no terminal dumps in report.md");
}

/// The extraction itself: optional groups and alternatives, placeholders.
#[test]
fn command_lines_expand() {
    assert_eq!(
        expand("gyrolat allan --input r.txt [--units deg-h|none] [--column NAME|N] --out o/"),
        [
            "gyrolat allan --input r.txt --out o/ --units deg-h",
            "gyrolat allan --input r.txt --out o/ --units none",
            "gyrolat allan --input r.txt --out o/",
        ]
    );
    assert_eq!(
        expand("gyrolat completions bash|zsh"),
        ["gyrolat completions bash", "gyrolat completions zsh"]
    );
    assert!(expand("gyrolat sweep --config F --threads 1").is_empty());
    assert_eq!(
        made_short("gyrolat estimators"),
        "gyrolat estimators --help"
    );
    let md = "Run\n\n    cargo run --release -- point --lat 1\n\nand `gyrolat man sweep`, not `cargo test`.\n";
    assert_eq!(
        command_lines(md),
        ["gyrolat point --lat 1", "gyrolat man sweep"]
    );
}
