//! The one vocabulary of every table gyrolat writes: each CSV column, each
//! key of a JSON row (`point --json`'s and `estimate --json`'s estimators,
//! `dwell.json`'s and `schemes.json`'s rows) and each column of the Python
//! module's DataFrames is one of [`WORDS`], and means the same thing
//! wherever it appears. README's table of columns is this one (a test
//! keeps them equal), and a test runs every writer and checks that it uses
//! only these words.
//!
//! Families: `<x>_norm` is `<x>_deg` normalised by `σ_U/(kU)` (Fig. 2's
//! unit); `<u>` in an Allan column is its unit, `deg_h` (°/h) or `record`
//! (the record's own units, `allan --units none`); `[key]` after a column
//! names the study key it is for (`first_order_systematic_deg[sensor.bias_deg_h]`);
//! a sweep's swept parameters are columns named by their study keys.

/// One word of the vocabulary: the column name and what it means.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Word {
    /// The column name (`<u>` stands for an Allan unit).
    pub name: &'static str,
    /// What it means, with its unit.
    pub meaning: &'static str,
}

macro_rules! words {
    ($( $name:literal => $meaning:literal, )+) => {
        /// Every word, in README's order.
        pub const WORDS: &[Word] = &[ $( Word { name: $name, meaning: $meaning }, )+ ];
    };
}

words! {
    "estimator" => "the estimator's name (`eq7`, `lsq_az`, …; `point` evaluates every one a scan serves)",
    "quantity" => "what it estimates: `azimuth` or `latitude`",
    "figure" => "Fig. 2's panel: `2a` (azimuth, eq. 7) or `2b` (latitude, eq. 9)",
    "lat_deg" => "true latitude φ, °",
    "az_deg" => "true initial azimuth A, °",
    "description" => "what the estimator computes, in words",
    "path" => "how the Monte Carlo draws the estimator: `reduced` (its linear combinations of the readings straight from their exact Gaussian law, as many normals as combinations) or `per reading`, with why",
    "trials" => "Monte Carlo trials run (0: first order only)",
    "undefined" => "trials where the estimator was undefined (a pole, an out-of-domain arccos), left out of every mc_ statistic",
    "mc_mean_deg" => "Monte Carlo mean error over the defined trials, ° (the systematic part)",
    "mc_mean_se_deg" => "standard error of mc_mean_deg, °",
    "mc_std_deg" => "Monte Carlo standard deviation of the error, °",
    "mc_std_lo_deg" => "lower end of mc_std_deg's 95 % confidence interval (kurtosis-based, valid for non-normal errors), °",
    "mc_std_hi_deg" => "upper end of that interval, °",
    "mc_rms_deg" => "Monte Carlo root mean square error, °",
    "mc_rms_lo_deg" => "lower end of mc_rms_deg's 95 % confidence interval (delta method on the mean square), °",
    "mc_rms_hi_deg" => "upper end of that interval, °",
    "mc_max_abs_err_deg" => "largest |error| over the trials, °",
    "mc_kurtosis" => "sample kurtosis of the error (3 for normal errors)",
    "noise_free_err_deg" => "the error on the noise-free readings, °: the exact systematic error of every systematic term",
    "noise_free_undefined" => "why the estimate on the noise-free readings is undefined, if it is",
    "first_order_std_deg" => "first-order (delta-method) σ of the error at the noise-free readings, °",
    "first_order_systematic_deg" => "first-order systematic error (calibration errors plus each systematic term's sensitivity times its value), °; with [key], that term's share",
    "first_order_rms_deg" => "√(first_order_std_deg² + first_order_systematic_deg²), °",
    "first_order_median_rms_deg" => "median over A = 15°, 45°, …, 345° of first_order_rms_deg, °",
    "first_order_in_ci" => "whether first_order_std_deg lies in the Monte Carlo σ's interval at the study's Bonferroni level (false: first order has stopped describing the cell)",
    "first_order_undefined" => "why the first order is undefined where the estimate is defined (`singular`, `pole`); absent where defined",
    "first_order_cov_deg2" => "first-order covariance of an azimuth and a latitude estimated from the same readings, °²",
    "first_order_corr" => "their first-order correlation coefficient",
    "sensitivities" => "each systematic term's first-order effect: its key, per_unit_deg and contribution_deg",
    "noise_budget" => "each random source's first-order σ: its source and first_order_std_deg",
    "sensitivity_deg_per_unit" => "with [key]: ∂error/∂value of that systematic term, ° per unit of its key",
    "second_order_mean_deg" => "second-order mean error the random errors cause, ½ tr(HΣ), °",
    "published_std_deg" => "σ by the paper's formula, eq. (10) for eq7 and (12) for eq9 (white noise only; inf where it diverges), °",
    "expected_mean_deg" => "noise_free_err_deg + second_order_mean_deg: the expected error, °",
    "expected_rms_deg" => "√(noise_free_err_deg² + first_order_std_deg²): the expected RMS error, °",
    "expected_median_rms_deg" => "median over A = 15°, 45°, …, 345° of expected_rms_deg, ° (ranks schemes)",
    "expected_worst_rms_deg" => "largest over A = 15°, 45°, …, 345° of expected_rms_deg, ° (ranks schemes with `--worst-azimuth`)",
    "meets_target" => "in a target search, whether the row's median (or worst) expected RMS at its set-up meets the target",
    "spin_up_s" => "a carousel's spin-up to its rate at the table's acceleration limit before its first sample, s (part of scan_s)",
    "expected_rms_in_ci" => "whether expected_rms_deg lies in the Monte Carlo RMS's 95 % interval",
    "estimate_deg" => "the estimate from recorded readings, °",
    "scheme" => "a scan scheme of `schemes` (`paper4`, `carousel`, `maytag`, …)",
    "source" => "an error source of a design's budget (`schemes_budget.csv`): a random process by name, or a systematic term by its study key",
    "parameter" => "what a scheme's split search varied (`flips`, `ring_positions`, `turns`)",
    "value" => "its value",
    "readings" => "readings per scan (positions, or carousel samples)",
    "dwell_s" => "dwell per position, s",
    "transition_s" => "transition between positions, s",
    "scan_s" => "the whole scan, first dwell to last (a carousel's spin-up included), s; in a target search the time the scheme needs",
    "flips" => "maytag flips",
    "ring_positions" => "positions of a horizontal ring",
    "turns" => "carousel turns",
    "rate_deg_s" => "carousel rate, °/s",
    "sample_rate_hz" => "samples per second",
    "time_s" => "a recorded sample's time, s from the record's start",
    "az_offset_deg" => "the sensor axis' azimuth offset from the initial axis at that sample, °",
    "elev_deg" => "its elevation, °",
    "position" => "the dwell a sample belongs to (an integer), or the paper's position number",
    "rate_deg_h" => "the sensor's rate output, °/h (in a recorded scan: rate_deg_s and rate_rad_s are read too)",
    "tau_s" => "Allan cluster time τ, s",
    "terms" => "terms averaged into that τ's Allan variance",
    "edf" => "its equivalent degrees of freedom (NIST SP 1065, for the noise that rules there)",
    "noise" => "the IEEE Std 952 term that rules the fitted curve there (Q, N, B, K, R, GM)",
    "in_fit" => "whether that τ is in the fitted range",
    "adev_<u>" => "overlapping Allan deviation",
    "adev_lo_<u>" => "lower end of its 95 % χ² interval",
    "adev_hi_<u>" => "upper end of it",
    "fit_adev_<u>" => "the fitted noise model's Allan deviation",
    "model_adev_<u>" => "the simulated sensor's exact Allan deviation",
}

/// The Allan units a column may carry.
pub const ALLAN_UNITS: [&str; 2] = ["deg_h", "record"];

/// Whether `column` is a word of the vocabulary, a family member of one
/// (`_norm`, an Allan unit, a `[key]` suffix), or one of `keys` (a
/// sweep's swept study keys).
///
/// ```
/// use gyrolat::io::vocabulary::is_word;
/// assert!(is_word("mc_std_deg", &[]));
/// assert!(is_word("mc_std_norm", &[]));
/// assert!(is_word("adev_lo_deg_h", &[]));
/// assert!(is_word("first_order_systematic_deg[sensor.bias_deg_h]", &[]));
/// assert!(is_word("sensor.arw_deg_rt_h", &["sensor.arw_deg_rt_h"]));
/// assert!(!is_word("std_deg", &[]));
/// assert!(!is_word("linear_std_deg", &[]));
/// ```
pub fn is_word(column: &str, keys: &[&str]) -> bool {
    if keys.contains(&column) {
        return true;
    }
    let base = column.split('[').next().unwrap_or(column);
    let known = |w: &str| WORDS.iter().any(|x| x.name == w);
    if known(base) {
        return true;
    }
    if let Some(stem) = base.strip_suffix("_norm")
        && known(&format!("{stem}_deg"))
    {
        return true;
    }
    ALLAN_UNITS.iter().any(|u| {
        base.strip_suffix(u)
            .is_some_and(|stem| known(&format!("{stem}<u>")))
    })
}
