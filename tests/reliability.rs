//! Reliability regressions found by an adversarial run: each test is one
//! case of that issue, numbered as there, and drives the command line
//! (`gyrolat` in a subprocess, files in temporary folders); the library
//! only where a test plays another run itself (case 10 holds an output
//! folder's lock) or names what the library names (its temporary files).
//!
//! Every test failed on the code it was written against (main at 49dea06)
//! and passes once the behaviour is fixed as the issue asks. Where the
//! issue allows more than one fix ("model it or refuse it"), the test
//! accepts each of them and only today's wrong behaviour fails. A refusal
//! is exit status 2, a first line on stderr naming the key, flag or value,
//! and no output written. Every process started here has a deadline and is
//! killed when it passes it; the study sizes keep each test to seconds in a
//! release build (cases 13 and 14 allow 20 s before they call a run hung).

use crate::common;

use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{ExitStatus, Output, Stdio};
use std::time::Duration;

use assert_cmd::Command;
use common::cli::*;
use common::study::Study;
use serde_json::Value;

fn sweep(cfg: &Path, out: &Path, extra: &[&str]) -> Output {
    gyrolat()
        .arg("sweep")
        .arg("--config")
        .arg(cfg)
        .arg("--out")
        .arg(out)
        .args(extra)
        .output()
        .unwrap()
}

/// `x` and `y` agree to 1e-9 absolute and relative (degrees), or are the same non-number.
fn close(x: &Value, y: &Value) -> bool {
    match (x.as_f64(), y.as_f64()) {
        (Some(a), Some(b)) => (a - b).abs() <= 1e-9 * (1.0 + b.abs()),
        _ => x == y,
    }
}

/// Every estimator's Monte Carlo statistics in two `point --json` outputs agree.
fn assert_same_point_stats(a: &Value, b: &Value, what: &str) {
    let (ea, eb) = (
        a["estimators"].as_array().unwrap(),
        b["estimators"].as_array().unwrap(),
    );
    assert_eq!(ea.len(), eb.len(), "{what}");
    for (x, y) in ea.iter().zip(eb) {
        assert_eq!(x["estimator"], y["estimator"], "{what}");
        for k in ["trials", "undefined", "mc_mean_deg", "mc_std_deg"] {
            assert!(
                close(&x[k], &y[k]),
                "{what}: {} {k} = {} but {} at the reduced value",
                x["estimator"],
                x[k],
                y[k]
            );
        }
    }
}

/// A CSV file as a header and rows of fields (gyrolat's CSVs quote nothing).
fn csv(p: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(p).unwrap();
    let mut lines = text
        .lines()
        .map(|l| l.split(',').map(str::to_string).collect::<Vec<_>>());
    let header = lines.next().unwrap();
    (header, lines.collect())
}

/// Two `sweep.csv` files agree in every column but those in `skip`: numbers
/// to 1e-9, everything else exactly.
fn assert_same_csv(a: &Path, b: &Path, skip: &[&str], what: &str) {
    let ((ha, ra), (hb, rb)) = (csv(a), csv(b));
    assert_eq!(ha, hb, "{what}: headers");
    assert_eq!(ra.len(), rb.len(), "{what}: rows");
    for (x, y) in ra.iter().zip(&rb) {
        for (j, col) in ha.iter().enumerate() {
            if skip.contains(&col.as_str()) {
                continue;
            }
            let same = match (x[j].parse::<f64>(), y[j].parse::<f64>()) {
                (Ok(p), Ok(q)) => {
                    (p - q).abs() <= 1e-9 * (1.0 + q.abs()) || (p.is_nan() && q.is_nan())
                }
                _ => x[j] == y[j],
            };
            assert!(
                same,
                "{what}: {} {col} = {} but {} at the reduced value",
                x[0], x[j], y[j]
            );
        }
    }
}

/// `x` reduced into [0, 360) exactly (the remainder of floating-point
/// numbers is exact), as the issue asks gyrolat to do; never -0.
fn reduced(x: f64) -> f64 {
    x.rem_euclid(360.0) + 0.0
}

/// An angle error `x` reduced exactly to the same direction in [−180, 180):
/// an error of 10¹⁶° is one of −80°. Compared with this, an implementation
/// that reduces every error into [0, 360) or into [−180, 180) passes alike
/// (it reduces both values to the same number), and the first-order
/// columns, linear in the error, are those of a sane error.
fn reduced_signed(x: f64) -> f64 {
    let r = x.rem_euclid(360.0);
    (if r >= 180.0 { r - 360.0 } else { r }) + 0.0
}

/// Azimuths far beyond one turn, each with its exact reduction.
/// 395824185999390 = 360·2⁴⁰ + 30 and 6333186975989790 = 360·2⁴⁴ + 30 are
/// exact in f64 (below 2⁵³).
const HUGE_AZIMUTHS: [&str; 6] = [
    "1e300",
    "-1e300",
    "1e16",
    "-1e16",
    "395824185999390",
    "6333186975989790",
];

// ---------------------------------------------------------------------------
// Case 1: huge azimuths.

/// Case 1: `point --az` far beyond one turn gives the same Monte Carlo
/// statistics as its exact reduction mod 360 (same seed, same noise).
#[test]
fn case1_point_huge_azimuth_equals_its_reduction() {
    for az in HUGE_AZIMUTHS {
        let r = reduced(az.parse().unwrap());
        let common = ["--lat", "45", "--noise-deg-h", "0.02", "--trials", "2000"];
        let big = point_json(&[&common[..], &[&format!("--az={az}")]].concat());
        let small = point_json(&[&common[..], &[&format!("--az={r}")]].concat());
        assert_same_point_stats(&big, &small, &format!("--az {az} vs {r}"));
    }
}

const CASE1_STUDY: &str = "seed = 7\ntrials = 2000\n\
estimators = [\"eq2\", \"eq5\", \"eq7\", \"eq7_arctg\", \"eq8\", \"eq8_eq7\", \"eq9\", \"lsq_az\", \"lsq_lat\"]\n\
[sensor]\nnoise_deg_h = 0.02\n[output]\nplots = false\n";

/// Case 1 (and case 2's `az_error_deg = 1e300`): a sweep with a grid
/// azimuth far beyond one turn writes the same `sweep.csv` (every column
/// but `az_deg`) as with its exact reduction into [0, 360); one with such a
/// supplied-azimuth error `[calibration] az_error_deg` the same as with the
/// error reduced exactly into [−180, 180) (see [`reduced_signed`]): Monte
/// Carlo statistics and first-order columns alike.
#[test]
fn case1_sweep_huge_grid_azimuth_and_az_error_equal_their_reduction() {
    let d = tempfile::tempdir().unwrap();
    for (i, v) in HUGE_AZIMUTHS.iter().enumerate() {
        let r = reduced(v.parse().unwrap());
        // The grid azimuth.
        let study =
            |az: &str| format!("{CASE1_STUDY}[grid]\nlat_deg = [-30, 45]\naz_deg = [{az}]\n");
        let (big, small) = (
            d.path().join(format!("g{i}")),
            d.path().join(format!("g{i}r")),
        );
        assert_success(
            &sweep(
                &write(d.path(), &format!("g{i}.toml"), &study(v)),
                &big,
                &[],
            ),
            v,
        );
        assert_success(
            &sweep(
                &write(d.path(), &format!("g{i}r.toml"), &study(&format!("{r:?}"))),
                &small,
                &[],
            ),
            &r,
        );
        assert_same_csv(
            &big.join("sweep.csv"),
            &small.join("sweep.csv"),
            &["az_deg"],
            &format!("grid az_deg = {v} vs {r}"),
        );
        // The calibration's supplied-azimuth error (eq. 8), at a plain azimuth.
        let study = |e: &str| {
            format!(
                "{CASE1_STUDY}[grid]\nlat_deg = [-30, 45]\naz_deg = [30]\n[calibration]\naz_error_deg = {e}\n"
            )
        };
        let r = reduced_signed(v.parse().unwrap());
        let (big, small) = (
            d.path().join(format!("c{i}")),
            d.path().join(format!("c{i}r")),
        );
        assert_success(
            &sweep(
                &write(d.path(), &format!("c{i}.toml"), &study(v)),
                &big,
                &[],
            ),
            v,
        );
        assert_success(
            &sweep(
                &write(d.path(), &format!("c{i}r.toml"), &study(&format!("{r:?}"))),
                &small,
                &[],
            ),
            &r,
        );
        assert_same_csv(
            &big.join("sweep.csv"),
            &small.join("sweep.csv"),
            &[],
            &format!("calibration.az_error_deg = {v} vs {r}"),
        );
    }
}

// ---------------------------------------------------------------------------
// Case 2: believed latitude outside [-90°, 90°]; az_error_deg mod 360.

/// Case 2: a latitude error that puts the believed latitude outside
/// [−90°, 90°] is refused naming `calibration.lat_error_deg`, in `sweep`
/// and in `point --config`; a believed latitude of exactly 90° is accepted.
#[test]
fn case2_believed_latitude_outside_range_is_refused() {
    let d = tempfile::tempdir().unwrap();
    let study = |lat: &str, e: &str| {
        format!(
            "trials = 200\nestimators = [\"eq2\", \"eq4\", \"eq7\"]\n[grid]\nlat_deg = {lat}\naz_deg = 30\n\
             [sensor]\nnoise_deg_h = 0.02\n[calibration]\nlat_error_deg = {e}\n[output]\nplots = false\n"
        )
    };
    // Believed latitudes 289°, −999911° and (for the cell at 45°) 95°.
    for (i, (lat, e)) in [("[45]", "244"), ("[45]", "-999956"), ("[-60, 45]", "50")]
        .iter()
        .enumerate()
    {
        let cfg = write(d.path(), &format!("l{i}.toml"), &study(lat, e));
        let out = d.path().join(format!("l{i}"));
        assert_refused(
            &sweep(&cfg, &out, &[]),
            &(lat, e),
            "calibration.lat_error_deg",
            Some(&out),
        );
        if *lat == "[45]" {
            let o = gyrolat()
                .args(["point", "--lat", "45", "--az", "30", "--config"])
                .arg(&cfg)
                .output()
                .unwrap();
            assert_refused(&o, &("point", e), "calibration.lat_error_deg", None);
        }
    }
    // Believed latitude 45° + 45° = 90°: in range.
    let cfg = write(d.path(), "edge.toml", &study("[45]", "45"));
    assert_success(
        &sweep(&cfg, &d.path().join("edge"), &[]),
        &"lat 45 + lat_error 45",
    );
}

/// Case 2: `[calibration] az_error_deg = 1e300` is taken mod 360 (≡ 0):
/// `point --config` gives the same statistics as with no error.
#[test]
fn case2_point_az_error_is_taken_mod_360() {
    let d = tempfile::tempdir().unwrap();
    let cfg = |e: &str| {
        write(
            d.path(),
            &format!("a{e}.toml"),
            &format!(
                "seed = 5\ntrials = 2000\n[sensor]\nnoise_deg_h = 0.02\n[calibration]\naz_error_deg = {e}\n"
            ),
        )
    };
    for (v, r) in [("1e300", "0"), ("1e16", "280")] {
        assert_eq!(reduced(v.parse().unwrap()), r.parse::<f64>().unwrap());
        let (a, b) = (cfg(v), cfg(r));
        let args = |c: &Path| {
            vec![
                "--lat".to_string(),
                "45".into(),
                "--az".into(),
                "30".into(),
                "--config".into(),
                c.display().to_string(),
            ]
        };
        let big = point_json(&args(&a).iter().map(String::as_str).collect::<Vec<_>>());
        let small = point_json(&args(&b).iter().map(String::as_str).collect::<Vec<_>>());
        assert_same_point_stats(&big, &small, &format!("az_error_deg = {v} vs {r}"));
    }
}

// ---------------------------------------------------------------------------
// Case 3: custom scan positions.

/// Case 3: a custom scan position that is not exactly two finite numbers
/// (extra elements, a string among them) is refused naming the positions.
/// The key is checked as `positions`: a fix may report it as
/// `scan.positions[i]` or through the TOML parser's line excerpt
/// (`positions = [[...`), as the parser already does for one element.
#[test]
fn case3_custom_positions_must_be_pairs() {
    let d = tempfile::tempdir().unwrap();
    let rest = "[180, 0], [270, 0], [0, 90], [0, -90]";
    for (i, bad) in [
        format!("[[0, 0, 12345], [90, 0], {rest}]"),
        format!("[[0, 0], [90, 0, \"junk\"], {rest}]"),
        format!("[[0, 0], [90, 0, 1, 2], {rest}]"),
    ]
    .iter()
    .enumerate()
    {
        let text = format!(
            "trials = 100\nestimators = [\"lsq_az\", \"lsq_lat\"]\n[grid]\nlat_deg = 45\naz_deg = 30\n\
             [scan]\nkind = \"custom\"\npositions = {bad}\n"
        );
        let cfg = write(d.path(), &format!("p{i}.toml"), &text);
        let out = d.path().join(format!("p{i}"));
        assert_refused(&sweep(&cfg, &out, &[]), bad, "positions", Some(&out));
    }
}

// ---------------------------------------------------------------------------
// Case 4: samples and white noise; NaN in allan.csv.

/// Case 4: `samples --noise-deg-h 0.5` either refuses the flag (exit 2
/// naming `--noise-deg-h`) or models the noise: σ > 0 in both modes of
/// `samples.json`. Never the silent σ = 0.
#[test]
fn case4_samples_white_noise_is_modelled_or_refused() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("s");
    let o = gyrolat()
        .args([
            "samples",
            "--noise-deg-h",
            "0.5",
            "--rate-hz",
            "1",
            "--hours",
            "1",
            "--scans",
            "200",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    if o.status.code() == Some(2) {
        assert_refused(
            &o,
            &"samples --noise-deg-h 0.5",
            "--noise-deg-h",
            Some(&out),
        );
        return;
    }
    assert_success(&o, &"samples --noise-deg-h 0.5");
    let v = read_json(&out.join("samples.json"));
    let modes = v["modes"].as_array().unwrap();
    assert!(!modes.is_empty());
    for m in modes {
        for mode in ["samples", "readings"] {
            let sigma = m[mode]["mc_std_deg"].as_f64().unwrap_or(0.0);
            assert!(
                sigma > 0.0,
                "{} {mode}: σ = {sigma} with noise 0.5 °/h: {m}",
                m["estimator"]
            );
        }
    }
    let allan = std::fs::read_to_string(out.join("allan.csv")).unwrap();
    assert!(
        !allan.to_lowercase().contains("nan"),
        "allan.csv has NaN:\n{allan}"
    );
}

/// Case 4: `allan.csv` never contains NaN, even for a sensor with no bias
/// terms to fit (the default sensor, with and without white noise). A run
/// may instead refuse such a sensor (exit 2), but not write NaN.
#[test]
fn case4_allan_csv_has_no_nan_without_bias_terms() {
    let d = tempfile::tempdir().unwrap();
    for (i, extra) in [vec![], vec!["--noise-deg-h", "0.5"]].iter().enumerate() {
        let out = d.path().join(format!("a{i}"));
        let o = gyrolat()
            .args(["samples", "--rate-hz", "1", "--hours", "1", "--scans", "0"])
            .args(extra)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        if o.status.code() == Some(2) {
            assert!(!out.exists(), "{extra:?}: refused but wrote output");
            continue;
        }
        assert_success(&o, extra);
        let allan = std::fs::read_to_string(out.join("allan.csv")).unwrap();
        assert!(
            !allan.to_lowercase().contains("nan"),
            "{extra:?}: allan.csv has NaN:\n{}",
            allan.lines().take(4).collect::<Vec<_>>().join("\n")
        );
    }
}

// ---------------------------------------------------------------------------
// Cases 5-8: shards and merge.

const SHARD_STUDY: &str = "seed = 3\ntrials = 300\nestimators = [\"eq7\", \"eq9\", \"lsq_az\"]\n\
[grid]\nlat_deg = [0, 30, 45, 60]\naz_deg = [0, 90]\n[sensor]\nnoise_deg_h = 0.02\n[output]\nplots = false\n";

/// Runs `study` as shards `1/n ..= n/n` into `dir/sh1 ..`; returns their folders.
fn shards(dir: &Path, study: &str, n: u32) -> Vec<PathBuf> {
    let cfg = write(dir, "study.toml", study);
    (1..=n)
        .map(|k| {
            let out = dir.join(format!("sh{k}"));
            assert_success(
                &sweep(&cfg, &out, &["--shard", &format!("{k}/{n}")]),
                &(k, n),
            );
            out
        })
        .collect()
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
    }
}

/// Every file of a folder and its bytes, sorted by name.
fn snapshot(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            (
                e.file_name().to_string_lossy().into_owned(),
                std::fs::read(e.path()).unwrap(),
            )
        })
        .collect();
    v.sort();
    v
}

fn merge(out: &Path, dirs: &[&Path]) -> Output {
    gyrolat()
        .arg("merge")
        .arg("--out")
        .arg(out)
        .args(dirs)
        .output()
        .unwrap()
}

/// Case 5: merge checks what the shards hold. A shard whose `cells.json`
/// was tampered with (two estimators' entries swapped, one dropped, one
/// renamed to an estimator outside the study or to a duplicate, `trials` or
/// `moments.n` edited, a negative `m2`) makes `merge` exit 2 naming that
/// shard's path, and nothing is written.
#[test]
fn case5_merge_refuses_tampered_cells() {
    let d = tempfile::tempdir().unwrap();
    let sh = shards(d.path(), SHARD_STUDY, 2);
    // The untampered shards merge (control).
    assert_success(
        &merge(&d.path().join("ok"), &[&sh[0], &sh[1]]),
        &"untampered merge",
    );
    type Tamper = fn(&mut Vec<Value>);
    let tampers: [(&str, Tamper); 8] = [
        ("swap eq7 and eq9", |c| {
            c[1]["estimators"].as_array_mut().unwrap().swap(0, 1)
        }),
        ("drop lsq_az", |c| {
            c[1]["estimators"].as_array_mut().unwrap().remove(2);
        }),
        ("rename eq7 to eq5", |c| {
            c[1]["estimators"][0]["id"] = "eq5".into()
        }),
        ("rename eq7 to eq9 (duplicate)", |c| {
            c[1]["estimators"][0]["id"] = "eq9".into()
        }),
        ("trials = 5", |c| c[1]["estimators"][0]["trials"] = 5.into()),
        ("moments.n = 5", |c| {
            c[1]["estimators"][0]["moments"]["n"] = 5.into()
        }),
        ("m2 = -1", |c| {
            c[1]["estimators"][0]["moments"]["m2"] = (-1).into()
        }),
        ("every cell's trials = 5", |c| {
            for cell in c.iter_mut() {
                for e in cell["estimators"].as_array_mut().unwrap() {
                    e["trials"] = 5.into();
                    e["moments"]["n"] = 5.into();
                }
            }
        }),
    ];
    for (i, (what, tamper)) in tampers.iter().enumerate() {
        let t = d.path().join(format!("tampered{i}"));
        copy_dir(&sh[1], &t);
        let p = t.join("cells.json");
        let mut doc = read_json(&p);
        let mut cells: Vec<Value> = serde_json::from_value(doc["cells"].take()).unwrap();
        assert!(cells.len() >= 2 && cells[1]["estimators"].as_array().unwrap().len() == 3);
        tamper(&mut cells);
        doc["cells"] = cells.into();
        std::fs::write(&p, serde_json::to_vec(&doc).unwrap()).unwrap();
        let out = d.path().join(format!("merged{i}"));
        assert_refused(
            &merge(&out, &[&sh[0], &t]),
            what,
            &t.display().to_string(),
            Some(&out),
        );
    }
}

/// Case 6: a manifest edited to an absurd split (`"shard": {"k": 1, "n":
/// 2^62}` or `u64::MAX`, with `cells_total` and a `cells.json` to match, so
/// that it passes the per-shard checks) makes `merge` exit 2, not abort
/// (exit 134: it allocated one flag per shard) or panic.
#[test]
fn case6_merge_of_an_absurd_split_exits_2() {
    let d = tempfile::tempdir().unwrap();
    let sh = shards(d.path(), SHARD_STUDY, 2);
    for (i, n) in [1u64 << 62, u64::MAX].into_iter().enumerate() {
        let t = d.path().join(format!("huge{i}"));
        copy_dir(&sh[0], &t);
        let mut m = read_json(&t.join("manifest.json"));
        m["shard"] = serde_json::json!({ "k": 1, "n": n });
        m["cells_total"] = n.into();
        m["cells"] = 1.into();
        std::fs::write(
            t.join("manifest.json"),
            serde_json::to_vec_pretty(&m).unwrap(),
        )
        .unwrap();
        let mut doc = read_json(&t.join("cells.json"));
        let first = doc["cells"].as_array().unwrap()[..1].to_vec();
        doc["cells"] = first.into();
        std::fs::write(t.join("cells.json"), serde_json::to_vec(&doc).unwrap()).unwrap();
        let out = d.path().join(format!("merged{i}"));
        let o = merge(&out, &[&t]);
        let err = stderr(&o);
        assert!(
            !err.contains("memory allocation") && !err.contains("panicked"),
            "n = {n}: {err}"
        );
        assert_eq!(o.status.code(), Some(2), "n = {n}: {:?}: {err}", o.status);
        assert!(!out.exists(), "n = {n}: wrote output");
    }
}

const SIXTEEN_CELLS: &str = "seed = 3\ntrials = 100\nestimators = [\"eq7\", \"eq9\"]\n\
[grid]\nlat_deg = [0, 30, 45, 60]\naz_deg = [0, 90, 180, 270]\n[output]\nplots = false\n";

/// Case 7: a shard with no cells (`--shard 20/20`, or the Slurm task
/// 100 of 100, of a 16-cell study) is refused at sweep time with exit 2
/// naming the shard, and nothing is written; `16/16` still runs.
#[test]
fn case7_an_empty_shard_is_refused_at_sweep_time() {
    let d = tempfile::tempdir().unwrap();
    let cfg = write(d.path(), "s16.toml", SIXTEEN_CELLS);
    for shard in ["20/20", "17/17"] {
        let out = d.path().join(shard.replace('/', "of"));
        let o = sweep(&cfg, &out, &["--shard", shard]);
        let err = stderr(&o);
        let names = first_line(&err).contains(shard) || first_line(&err).contains("--shard");
        assert!(
            o.status.code() == Some(2) && names,
            "--shard {shard}: {:?}: {err}",
            o.status
        );
        assert!(!out.exists(), "--shard {shard}: wrote output");
    }
    let out = d.path().join("slurm");
    let o = gyrolat()
        .args(["sweep", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(&out)
        .env("SLURM_ARRAY_TASK_ID", "100")
        .env("SLURM_ARRAY_TASK_COUNT", "100")
        .env("SLURM_ARRAY_TASK_MIN", "1")
        .output()
        .unwrap();
    let err = stderr(&o);
    let names =
        first_line(&err).contains("100/100") || first_line(&err).contains("SLURM_ARRAY_TASK");
    assert!(
        o.status.code() == Some(2) && names,
        "Slurm task 100/100: {:?}: {err}",
        o.status
    );
    assert!(!out.exists(), "Slurm task 100/100: wrote output");
    assert_success(
        &sweep(&cfg, &d.path().join("last"), &["--shard", "16/16"]),
        &"--shard 16/16",
    );
}

/// Case 8: with shards 1/4 and 3/4 given, merge's error lists both missing
/// shards, 2 and 4 (as `2/4` … `4/4`, or a list such as `2, 4`).
#[test]
fn case8_merge_lists_every_missing_shard() {
    let d = tempfile::tempdir().unwrap();
    let sh = shards(d.path(), SIXTEEN_CELLS, 4);
    let out = d.path().join("merged");
    let o = merge(&out, &[&sh[0], &sh[2]]);
    let err = stderr(&o);
    let line = first_line(&err);
    assert_eq!(o.status.code(), Some(2), "{err}");
    let both = (line.contains("2/4") && line.contains("4/4"))
        || ["2, 4", "2 and 4", "2,4", "[2, 4]"]
            .iter()
            .any(|s| line.contains(s));
    assert!(both, "missing shards 2 and 4 not both named: {err}");
    assert!(!out.exists());
}

/// Case 8: `merge --out sh1 sh1 sh2` (the output is one of the inputs) is
/// refused with exit 2 and leaves `sh1` byte for byte as it was.
#[test]
fn case8_merge_into_one_of_its_inputs_is_refused() {
    let d = tempfile::tempdir().unwrap();
    let sh = shards(d.path(), SHARD_STUDY, 2);
    let before = snapshot(&sh[0]);
    let o = merge(&sh[0], &[&sh[0], &sh[1]]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "merge --out sh1 sh1 sh2: {:?}: {}",
        o.status,
        stderr(&o)
    );
    assert!(
        snapshot(&sh[0]) == before,
        "merge --out sh1 sh1 sh2 changed sh1"
    );
}

// ---------------------------------------------------------------------------
// Case 9: the main job's outputs, all or nothing across its folders.

/// The regular files under `dir` (its subfolders too), by relative path, with their bytes.
fn tree(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let name = p.strip_prefix(dir).unwrap().display().to_string();
                v.push((name, std::fs::read(&p).unwrap()));
            }
        }
    }
    v.sort();
    v
}

/// Case 9: a rerun of `reproduce` (another seed) whose sensor-study folder
/// cannot be written (a regular file stands where `samples_tactical_fog/`
/// goes: as root, read-only permissions would not stop the write) fails
/// with exit 1 and leaves every file of the previous run as it was, the
/// top-level figure, report and manifest and the dwell study's folder
/// alike, with no temporary file left behind.
#[test]
fn case9_reproduce_is_all_or_nothing_across_folders() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("results");
    let o = run([
        "reproduce",
        "--trials",
        "300",
        "--seed",
        "1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_success(&o, &"first reproduce");
    let sub = out.join("samples_tactical_fog");
    std::fs::remove_dir_all(&sub).unwrap();
    std::fs::write(&sub, "not a folder\n").unwrap();
    let before = tree(&out);
    let o = run([
        "reproduce",
        "--trials",
        "300",
        "--seed",
        "7",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(1),
        "rerun: {:?}: {}",
        o.status,
        stderr(&o)
    );
    assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
    let after = tree(&out);
    let names = |t: &[(String, Vec<u8>)]| t.iter().map(|(n, _)| n.clone()).collect::<Vec<_>>();
    assert_eq!(names(&after), names(&before), "files added or removed");
    for ((n, a), (_, b)) in after.iter().zip(&before) {
        assert!(a == b, "{n} was replaced by a run that failed");
    }
}

// ---------------------------------------------------------------------------
// Case 10: two runs into one folder.

/// A two-cell study (latitudes 30° and 50°) of white noise, without plots.
fn two_cell_study(seed: u64, trials: u64, estimators: &[&str]) -> String {
    Study::new()
        .set("seed", seed as i64)
        .set("trials", trials as i64)
        .set("estimators", estimators.to_vec())
        .set("grid.lat_deg", vec![30, 50])
        .set("grid.az_deg", 30)
        .set("sensor.noise_deg_h", 0.02)
        .set("output.plots", false)
        .text()
}

/// Case 10: a second run into the `--out` folder of a run in progress is
/// refused (exit 1, its message naming the folder) and writes nothing into
/// it; once the first ends, a run into the folder succeeds, and no lock
/// outlives its run. The run in progress is this test holding the folder's
/// lock in-process (the library's `OutputLock`, which every command takes
/// before it computes), so that nothing depends on timing. (The first
/// version of this test timed a real sweep and stopped it with SIGSTOP.)
#[test]
fn case10_a_second_run_into_a_busy_folder_is_refused() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("busy");
    let cfg = write(
        d.path(),
        "b.toml",
        &two_cell_study(2, 1000, &["eq7", "eq9"]),
    );
    let held = gyrolat::io::OutputLock::acquire(&out).unwrap();
    let o = sweep(&cfg, &out, &[]);
    let err = stderr(&o);
    assert_eq!(
        o.status.code(),
        Some(1),
        "second run: {:?}: {err}",
        o.status
    );
    assert!(
        first_line(&err).contains(&out.display().to_string()),
        "the message does not name the folder: {err}"
    );
    assert_eq!(
        names_in(&out),
        [gyrolat::io::LOCK_FILE],
        "the refused run wrote into the busy folder"
    );
    drop(held);
    assert!(!out.exists(), "the holder's empty folder is left behind");
    for run in ["a run after the first", "a later run into the same folder"] {
        assert_success(&sweep(&cfg, &out, &[]), &run);
        assert!(
            !out.join(gyrolat::io::LOCK_FILE).exists(),
            "{run} left its lock behind"
        );
    }
}

// ---------------------------------------------------------------------------
// Case 11: stale temporary files.

/// Case 11: a run removes the temporary files a killed run (whose PID no
/// longer exists) left in its output folder, and leaves alone those of a
/// live process (here this test's own PID). (Temporary files are named
/// `.NAME.gyrolat-tmp-PID` since issue 26, which made the cleaner spare
/// every other file: `tests/adversarial.rs`, case 2.)
#[test]
fn case11_stale_temporary_files_are_removed_live_ones_kept() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("out");
    std::fs::create_dir(&out).unwrap();
    let dead = dead_pid();
    let live = std::process::id();
    let tag = gyrolat::io::TEMP_TAG;
    let stale = [
        format!(".sweep.csv{tag}{dead}"),
        format!(".cells.json{tag}{dead}"),
    ];
    for s in &stale {
        write(&out, s, "left by a killed run\n");
    }
    let mine = write(&out, &format!(".sweep.csv{tag}{live}"), "a live run's\n");
    let cfg = write(d.path(), "s.toml", &two_cell_study(1, 1000, &["eq7"]));
    assert_success(&sweep(&cfg, &out, &[]), &"sweep");
    for s in &stale {
        assert!(
            !out.join(s).exists(),
            "{s} (PID {dead} does not exist) is still there"
        );
    }
    assert_eq!(
        std::fs::read_to_string(&mine).unwrap(),
        "a live run's\n",
        "a live process's temporary file was touched"
    );
}

// ---------------------------------------------------------------------------
// Case 12: samples --scans.

/// Case 12: `samples --scans` far beyond what can run (2⁶³ − 1, 10¹¹) is
/// refused with exit 2 naming `--scans`, at once (20 s deadline; the child's
/// address space is capped at 4 GiB so that an attempt shows as an abort).
#[test]
fn case12_absurd_scan_counts_are_refused() {
    let d = tempfile::tempdir().unwrap();
    for scans in ["9223372036854775807", "100000000000"] {
        let out = d.path().join(format!("s{scans}"));
        let mut c = std_gyrolat();
        c.args([
            "samples",
            "--rate-hz",
            "1",
            "--hours",
            "1",
            "--scans",
            scans,
            "--out",
        ])
        .arg(&out);
        limit_memory(&mut c, 4 << 30);
        let o = Command::from_std(c)
            .timeout(Duration::from_secs(20))
            .output()
            .unwrap();
        assert_refused(&o, &format!("--scans {scans}"), "--scans", Some(&out));
    }
}

/// Case 12: a long `samples --scans 10000000` run honours SIGINT as the
/// other commands do: sent 1 s after the start, the run exits 130 within
/// 5 s and writes nothing. (Today `samples` has no handler: it dies of the
/// signal, or runs on if it inherited SIGINT ignored, as under `cmd &`.)
#[test]
fn case12_samples_honours_sigint() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("s");
    let mut p = Spawned::start(
        std_gyrolat()
            .args(["samples", "--scans", "10000000", "--out"])
            .arg(&out)
            .stdout(Stdio::null())
            .stderr(Stdio::null()),
    );
    std::thread::sleep(Duration::from_secs(1));
    assert!(
        p.0.try_wait().unwrap().is_none(),
        "samples --scans 10000000 ended within 1 s"
    );
    send(p.pid(), libc::SIGINT);
    let s = p.wait_for(Duration::from_secs(5));
    assert!(s.is_some(), "samples did not stop within 5 s of SIGINT");
    let s = s.unwrap();
    assert_eq!(s.code(), Some(130), "samples after SIGINT: {s:?}");
    assert!(!out.exists(), "an interrupted samples run wrote output");
}

// ---------------------------------------------------------------------------
// Case 13: resource bounds.

/// Runs `sweep` of `study` with the child's address space capped at
/// `cap` bytes; its exit status within `limit` (`None`: still running, then
/// killed), stderr, and its output folder.
fn capped_sweep(
    d: &Path,
    name: &str,
    study: &str,
    cap: u64,
    limit: Duration,
) -> (Option<ExitStatus>, String, PathBuf) {
    let cfg = write(d, &format!("{name}.toml"), study);
    let out = d.join(name);
    let err_path = d.join(format!("{name}.err"));
    let mut c = std_gyrolat();
    c.arg("sweep")
        .arg("--config")
        .arg(&cfg)
        .arg("--out")
        .arg(&out)
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(&err_path).unwrap());
    limit_memory(&mut c, cap);
    let mut p = Spawned::start(&mut c);
    let s = p.wait_for(limit);
    drop(p);
    (s, std::fs::read_to_string(&err_path).unwrap(), out)
}

/// Case 13: a study whose output cannot fit in memory (10⁶ cells, the
/// tactical FOG preset and all nine estimators: 9·10⁶ rows, about 11 GB of
/// results and files, where the child's address space is capped at 4 GiB)
/// is refused at once: exit 2 within 20 s with a message that mentions
/// memory, writing nothing; never exit 134 (an aborted allocation) after
/// minutes of work.
///
/// (Changed from the first version of this test, whose study was 10⁶ cells
/// of a 3600-position ring with two estimators: once cells are built as
/// they are run, that study holds about 3.3 GB at its peak (2.4 GB of
/// output and one 0.9 GB cell at a time), so it fits under the cap and
/// legitimately runs, for days. As that test's comment asked, bounded
/// memory is now checked by a study that finishes:
/// [`case13_ring_cells_are_built_as_they_run`].)
#[test]
fn case13_an_absurd_study_is_refused_up_front() {
    let d = tempfile::tempdir().unwrap();
    let (s, err, out) = capped_sweep(
        d.path(),
        "big",
        "seed = 1\ntrials = 10\n\
         estimators = [\"eq2\", \"eq5\", \"eq7\", \"eq7_arctg\", \"eq8\", \"eq8_eq7\", \"eq9\", \"lsq_az\", \"lsq_lat\"]\n\
         [grid]\nlat_deg = { from = -80, to = 80, count = 1000 }\naz_deg = { from = 0, to = 359, count = 1000 }\n\
         [sensor]\npreset = \"tactical_fog\"\n[output]\nplots = false\n",
        4 << 30,
        Duration::from_secs(20),
    );
    let Some(s) = s else {
        panic!("still running after 20 s: not refused up front ({err})");
    };
    assert_ne!(s.signal(), Some(libc::SIGABRT), "aborted (exit 134): {err}");
    assert_eq!(s.code(), Some(2), "{s:?}: {err}");
    assert!(
        first_line(&err).to_lowercase().contains("memory"),
        "refused, but not for its memory: {err}"
    );
    assert!(!out.exists(), "refused but wrote output");
}

/// Case 13: the cells of a ring study are built as they are run and
/// dropped, not all before the Monte Carlo starts: eight cells of a
/// 1500-position ring with the tactical FOG preset take about 160 MB each
/// (every random source's 1502² covariance), 1.3 GB all at once, more than
/// the 1 GiB the child may map here (today's code aborts); built a few at a
/// time, the study runs (exit 0) and writes its eight cells.
#[test]
fn case13_ring_cells_are_built_as_they_run() {
    let d = tempfile::tempdir().unwrap();
    let (s, err, out) = capped_sweep(
        d.path(),
        "ring",
        "seed = 1\ntrials = 10\nestimators = [\"lsq_az\", \"lsq_lat\"]\n\
         [grid]\nlat_deg = [30, 50]\naz_deg = [0, 30, 60, 90]\n\
         [sensor]\npreset = \"tactical_fog\"\n[scan]\nkind = \"ring\"\nring_positions = 1500\nvertical = true\n\
         [output]\nplots = false\n",
        1 << 30,
        Duration::from_secs(120),
    );
    let Some(s) = s else {
        panic!("still running after 120 s ({err})");
    };
    assert_ne!(s.signal(), Some(libc::SIGABRT), "aborted (exit 134): {err}");
    assert!(s.success(), "{s:?}: {err}");
    let cells = read_json(&out.join("cells.json"));
    assert_eq!(cells["cells"].as_array().map(Vec::len), Some(8), "{err}");
}

// ---------------------------------------------------------------------------
// Case 14: threads.

/// Case 14: `RAYON_NUM_THREADS=100000` does not hang `point`: within 20 s it
/// exits 0 (threads capped) or 2 (naming RAYON_NUM_THREADS), never panics.
#[test]
fn case14_a_huge_rayon_num_threads_does_not_hang() {
    let o = gyrolat()
        .args([
            "point",
            "--lat",
            "45",
            "--az",
            "30",
            "--noise-deg-h",
            "0.02",
            "--trials",
            "1000",
        ])
        .env("RAYON_NUM_THREADS", "100000")
        .timeout(Duration::from_secs(20))
        .output()
        .unwrap();
    let err = stderr(&o);
    assert!(!err.contains("panicked"), "{err}");
    match o.status.code() {
        Some(0) => {}
        Some(2) => assert!(first_line(&err).contains("RAYON_NUM_THREADS"), "{err}"),
        _ => panic!(
            "RAYON_NUM_THREADS=100000: {:?} (killed at the 20 s deadline if signal 9): {err}",
            o.status
        ),
    }
}

/// Case 14: `--threads N` exists on `point`, `sweep` and `fig2`:
/// `--threads 1` runs, `--threads 0` and `--threads abc` are refused with
/// exit 2 naming `--threads` (and not as an unknown flag), writing nothing.
#[test]
fn case14_threads_flag_is_validated_and_honoured() {
    let d = tempfile::tempdir().unwrap();
    let cfg = write(
        d.path(),
        "s.toml",
        &two_cell_study(1, 2000, &["eq7", "lsq_az"]),
    );
    let cmd = |which: &str, threads: &str, out: &Path| -> Vec<String> {
        let t = vec!["--threads".to_string(), threads.to_string()];
        let o = vec!["--out".to_string(), out.display().to_string()];
        let base: Vec<String> = match which {
            "point" => [
                "point",
                "--lat",
                "45",
                "--az",
                "30",
                "--noise-deg-h",
                "0.02",
                "--trials",
                "1000",
            ]
            .map(String::from)
            .to_vec(),
            "sweep" => vec!["sweep".into(), "--config".into(), cfg.display().to_string()],
            _ => ["fig2", "--trials", "1000"].map(String::from).to_vec(),
        };
        let mut v = base;
        v.extend(t);
        if which != "point" {
            v.extend(o);
        }
        v
    };
    for which in ["point", "sweep", "fig2"] {
        for bad in ["0", "abc"] {
            let out = d.path().join(format!("{which}-{bad}"));
            let args = cmd(which, bad, &out);
            let o = run(&args);
            let err = stderr(&o);
            assert!(
                !err.contains("unexpected argument"),
                "{args:?}: --threads is not a flag: {err}"
            );
            assert_refused(
                &o,
                &args,
                "--threads",
                (which != "point").then_some(out.as_path()),
            );
        }
        let out = d.path().join(format!("{which}-1"));
        let args = cmd(which, "1", &out);
        assert_success(&run(&args), &args);
    }
}

// ---------------------------------------------------------------------------
// Small cases.

/// Small case (schedule errors): `[schedule] order = [1, 1, 2, 3, 4, 5]`
/// is refused with a first line naming `schedule.order` and the value (the
/// list, or the repeated position), not `schedule = : scan: …`.
#[test]
fn small_schedule_order_error_names_key_and_value() {
    let d = tempfile::tempdir().unwrap();
    let cfg = write(
        d.path(),
        "o.toml",
        "trials = 10\n[grid]\nlat_deg = 45\naz_deg = 30\n[schedule]\norder = [1, 1, 2, 3, 4, 5]\n",
    );
    let out = d.path().join("o");
    let o = sweep(&cfg, &out, &[]);
    assert_refused(
        &o,
        &"order = [1, 1, 2, 3, 4, 5]",
        "schedule.order",
        Some(&out),
    );
    let err = stderr(&o);
    let line = first_line(&err);
    assert!(
        line.contains("1, 1, 2, 3, 4, 5") || line.contains("schedule.order = 1"),
        "the value is not named: {err}"
    );
}

/// Small case (huge numbers in messages): a rejected 1e±300 is printed in
/// short form (`-1e300`, `-1e-300`, `1e300`), the first line under 200
/// characters, not as a 300-digit decimal.
#[test]
fn small_messages_print_huge_numbers_briefly() {
    let d = tempfile::tempdir().unwrap();
    let cases = [
        ("[sensor]\nnoise_deg_h = -1e300\n", "-1e300"),
        ("[sensor]\nnoise_deg_h = -1e-300\n", "-1e-300"),
    ];
    for (i, (table, shown)) in cases.iter().enumerate() {
        let cfg = write(
            d.path(),
            &format!("n{i}.toml"),
            &format!("trials = 10\n[grid]\nlat_deg = 45\naz_deg = 30\n{table}"),
        );
        let out = d.path().join(format!("n{i}"));
        let o = sweep(&cfg, &out, &[]);
        assert_refused(&o, table, shown, Some(&out));
        assert!(first_line(&stderr(&o)).len() < 200, "{}", stderr(&o));
    }
    let cfg = write(
        d.path(),
        "lat.toml",
        "trials = 10\n[grid]\nlat_deg = [1e300]\naz_deg = 30\n",
    );
    let out = d.path().join("lat");
    let o = sweep(&cfg, &out, &[]);
    assert_refused(&o, &"grid.lat_deg = 1e300", "1e300", Some(&out));
    assert!(first_line(&stderr(&o)).len() < 200, "{}", stderr(&o));
    for args in [
        ["--lat", "1e300", "--az", "0"],
        ["--lat", "45", "--az", "0"],
    ] {
        let mut a = vec!["point", "--trials", "10"];
        a.extend(args);
        if args[1] == "45" {
            a.extend(["--noise-deg-h", "-1e300"]);
        }
        let o = run(&a);
        let shown = if args[1] == "45" { "-1e300" } else { "1e300" };
        assert_refused(&o, &a, shown, None);
        assert!(first_line(&stderr(&o)).len() < 200, "{}", stderr(&o));
    }
}

/// Small case (`point --config` with a ring scan): `point` either runs the
/// study's ring (8 horizontal positions plus up and down: 10 readings, and
/// `lsq_az` among the estimators) or refuses with exit 2 and a first line
/// saying the scan is the reason (it names the ring or `scan.kind`). Today
/// it silently uses the paper's six positions, or fails on a schedule
/// sized for the ring ("needs one per scan position (6)").
#[test]
fn small_point_with_a_ring_scan_uses_it_or_says_why_not() {
    let d = tempfile::tempdir().unwrap();
    let ring = "trials = 200\nestimators = [\"eq7\", \"lsq_az\", \"lsq_lat\"]\n[grid]\nlat_deg = 45\naz_deg = 30\n\
                [sensor]\nnoise_deg_h = 0.02\n[scan]\nkind = \"ring\"\nring_positions = 8\nvertical = true\n";
    let cases = [
        ring.to_string(),
        format!("{ring}[schedule]\ndwell_factors = [1, 1, 1, 1, 1, 1, 1, 1, 2, 2]\n"),
    ];
    for (i, text) in cases.iter().enumerate() {
        let cfg = write(d.path(), &format!("ring{i}.toml"), text);
        let o = gyrolat()
            .args(["point", "--lat", "45", "--az", "30", "--json", "--config"])
            .arg(&cfg)
            .output()
            .unwrap();
        let err = stderr(&o);
        match o.status.code() {
            Some(0) => {
                let v: Value = serde_json::from_slice(&o.stdout).unwrap();
                let n = v["readings"].as_array().map_or(0, Vec::len);
                assert_eq!(
                    n, 10,
                    "case {i}: point ran {n} positions, not the ring's 10"
                );
                let names: Vec<&str> = v["estimators"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .filter_map(|e| e["estimator"].as_str())
                    .collect();
                assert!(names.contains(&"lsq_az"), "case {i}: {names:?}");
            }
            Some(2) => {
                let line = first_line(&err);
                assert!(
                    line.contains("ring") || line.contains("scan.kind"),
                    "case {i}: the message does not say the scan is why: {err}"
                );
            }
            _ => panic!("case {i}: {:?}: {err}", o.status),
        }
    }
}
