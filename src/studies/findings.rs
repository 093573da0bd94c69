//! What a Fig. 2 run found: every number `report.md` states about the
//! figure, computed here from the run so that the report only formats
//! them. The comparisons with the published formulas and with first
//! order, cell by cell and per azimuth; a verdict with its evidence on
//! each qualitative claim of the paper; the Monte Carlo means against
//! second order and the noise at which the bias becomes a share of σ; and
//! where first order departs first in the validity map.

use serde::Serialize;

use crate::studies::fig2::{
    Fig2, Fig2Config, MeanCheck, Panel, Row, bias_reaches, first_order_at, mean_check,
};

/// A cell's Monte Carlo σ against a reference σ there (published or first
/// order), normalised.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Deviation {
    /// Latitude, degrees.
    pub lat_deg: f64,
    /// Azimuth, degrees.
    pub az_deg: f64,
    /// Monte Carlo σ.
    pub mc_std_norm: f64,
    /// Its 95 % interval.
    pub mc_std_lo_norm: f64,
    /// Its 95 % interval.
    pub mc_std_hi_norm: f64,
    /// The reference σ.
    pub reference: f64,
    /// `mc_std_norm / reference − 1`.
    pub relative: f64,
    /// `(mc_std_norm − reference)` in standard errors of the Monte Carlo σ.
    pub z: f64,
}

/// One azimuth's curve against the published formula.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AzimuthCurve {
    /// Azimuth, degrees.
    pub az_deg: f64,
    /// Cells of the curve.
    pub cells: usize,
    /// Latitudes where the published σ lies outside the Monte Carlo interval.
    pub outside_lats: Vec<f64>,
    /// Largest `|MC/published − 1|` where the published value is finite.
    pub worst_relative: f64,
    /// Largest `published/MC` where the published value is finite.
    pub worst_published_over_mc: f64,
}

/// One panel against the published formula and first order.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PanelFindings {
    /// The panel.
    pub panel: Panel,
    /// Cells.
    pub cells: usize,
    /// Trials over all cells.
    pub trials: u64,
    /// Undefined trials over all cells.
    pub undefined: u64,
    /// Widest half-width of a cell's 95 % interval of σ, relative to σ.
    pub widest_half_ci: f64,
    /// Largest relative difference between the published formula and
    /// first order over the cells where both are finite (rounding where
    /// they are one formula, as (11) and first order are).
    pub published_vs_first_order: f64,
    /// The cell of largest `|MC/published − 1|` (published finite).
    pub largest_from_published: Option<Deviation>,
    /// The cell of largest `|MC/first order − 1|`.
    pub largest_from_first_order: Option<Deviation>,
    /// Cells where the published formula diverges, with the Monte Carlo σ
    /// there: (latitude, azimuth, σ).
    pub published_diverges: Vec<(f64, f64, f64)>,
    /// Cells whose published σ lies outside the Monte Carlo interval.
    pub published_outside: usize,
    /// Cells whose first-order σ lies outside it.
    pub first_order_outside: usize,
    /// Cells where first order is defined.
    pub first_order_defined: usize,
    /// Per azimuth of the grid.
    pub curves: Vec<AzimuthCurve>,
}

/// A claim of the paper and the verdict of this run on it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Claim {
    /// Whether the run bears the claim out.
    pub holds: bool,
    /// The evidence.
    pub evidence: Evidence,
}

/// The numbers behind a verdict.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum Evidence {
    /// (7) smallest near the equator with A ≈ ±90°: the grid's smallest σ
    /// and where, σ at (equator, largest A) and its gap in standard
    /// errors, and first order there.
    SmallestNearEquator {
        /// The grid's smallest σ: (latitude, azimuth, σ).
        min: (f64, f64, f64),
        /// σ at the lowest latitude and largest azimuth: (latitude, azimuth, σ).
        equator: (f64, f64, f64),
        /// The gap between them in standard errors.
        gap_se: f64,
        /// First order at that equator cell.
        first_order: f64,
    },
    /// (7) largest with A = 0 at every latitude.
    LargestAtZero {
        /// The smallest azimuth of the grid.
        az_deg: f64,
        /// Latitudes of the grid.
        lats: usize,
        /// Latitudes where the largest σ is at another azimuth.
        elsewhere: Vec<f64>,
    },
    /// (7) grows without bound towards the pole.
    GrowsTowardsPole {
        /// The azimuth of the curve compared.
        az_deg: f64,
        /// (latitude, σ) at the lowest latitude.
        low: (f64, f64),
        /// (latitude, σ) at the highest.
        high: (f64, f64),
        /// What first order's sec φ predicts for that growth.
        sec_growth: f64,
        /// Whether every curve rises with latitude (within 1 %).
        monotone: bool,
    },
    /// (9) smallest with A = 0 at polar latitudes.
    SmallestPolarAtZero {
        /// The grid's smallest σ: (latitude, azimuth, σ).
        min: (f64, f64, f64),
        /// First order's minimum over A in 0.1° steps at that latitude: (A, σ).
        fine_min: Option<(f64, f64)>,
        /// First order at A = 0 there.
        first_order_at_zero: Option<f64>,
    },
    /// (9) grows only moderately towards the equator with A = 0.
    ModerateGrowth {
        /// (latitude, σ) at the highest latitude.
        high: (f64, f64),
        /// (latitude, σ) at the lowest.
        low: (f64, f64),
    },
    /// (9) critical near the equator as A → ±90°.
    CriticalAtEquator {
        /// The lowest latitude.
        lat_deg: f64,
        /// The Monte Carlo σ's range over the azimuths there.
        mc_range: (f64, f64),
        /// First order there, for every A: √2/2·√3.
        first_order: f64,
        /// The published σ there per azimuth.
        published: Vec<(f64, f64)>,
    },
}

/// The paper's qualitative claims, checked.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Claims {
    /// On the azimuth by (7).
    pub azimuth: Vec<Claim>,
    /// On the latitude by (9).
    pub latitude: Vec<Claim>,
    /// (9) at ±90° at φ = 45°: first order for +A and −A, and (13)'s one
    /// value for both.
    pub sign_of_azimuth: Option<(f64, f64, f64)>,
}

/// The noise at which the bias reaches a share of σ, at one latitude, per
/// panel and share (1 %, 10 %): the smallest over the azimuths, and which.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BiasThreshold {
    /// Latitude, degrees.
    pub lat_deg: f64,
    /// Fig. 2a at 1 % and 10 %, then Fig. 2b: (σ_U/(kU), azimuth), `None`
    /// where there is no bias.
    pub levels: [Option<(f64, f64)>; 4],
}

/// Monte Carlo means against second order, and the bias against σ.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MeanFindings {
    /// Per panel, with its three worst cells.
    pub panels: Vec<(Panel, MeanCheck)>,
    /// Both panels.
    pub all: MeanCheck,
    /// Half-width of the 95 % band of χ²/dof for `all.cells`.
    pub band: f64,
    /// Cells whose second-order bias is at least 1 % and 10 % of σ.
    pub over_1_and_10_percent: (usize, usize),
    /// The largest bias/σ, and where: (share, panel, latitude, azimuth).
    pub largest: Option<(f64, Panel, f64, f64)>,
    /// Where the bias reaches 1 % and 10 % of σ, at some latitudes.
    pub thresholds: Vec<BiasThreshold>,
}

/// The validity map's summary per panel.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ValidityFindings {
    /// The panel.
    pub panel: Panel,
    /// The lowest noise at which first order departs, where (the highest
    /// latitude on a tie), and Monte Carlo/first order there: (σ_U/(kU),
    /// latitude, azimuth, ratio).
    pub first_departure: Option<(f64, f64, f64, Option<f64>)>,
    /// Places where first order holds up to the largest level.
    pub never: usize,
}

/// Everything the report says about Fig. 2.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Findings {
    /// Per panel.
    pub panels: Vec<PanelFindings>,
    /// The paper's claims.
    pub claims: Claims,
    /// The means.
    pub means: MeanFindings,
    /// The validity map.
    pub validity: Vec<ValidityFindings>,
}

impl Findings {
    /// The findings of `f`.
    pub fn of(f: &Fig2) -> Self {
        Self {
            panels: Panel::BOTH.iter().map(|&p| panel(f, p)).collect(),
            claims: claims(f),
            means: means(f),
            validity: Panel::BOTH.iter().map(|&p| validity(f, p)).collect(),
        }
    }

    /// The findings on panel `p`.
    pub fn panel(&self, p: Panel) -> &PanelFindings {
        &self.panels[p as usize]
    }
}

fn rows(f: &Fig2, p: Panel) -> Vec<&Row> {
    f.rows.iter().filter(|r| r.figure == p).collect()
}

fn at(f: &Fig2, p: Panel, lat: f64, az: f64) -> Option<&Row> {
    f.rows
        .iter()
        .find(|r| r.figure == p && r.lat_deg == lat && r.az_deg == az)
}

/// The cell of `rs` whose Monte Carlo σ departs most, relatively, from
/// `reference` (where that is finite and positive).
fn largest(rs: &[&Row], reference: impl Fn(&Row) -> Option<f64>) -> Option<Deviation> {
    rs.iter()
        .filter_map(|r| {
            let refv = reference(r).filter(|v| v.is_finite() && *v > 0.0)?;
            let mc = r.mc_std_norm?;
            Some(Deviation {
                lat_deg: r.lat_deg,
                az_deg: r.az_deg,
                mc_std_norm: mc,
                mc_std_lo_norm: r.mc_std_lo_norm?,
                mc_std_hi_norm: r.mc_std_hi_norm?,
                reference: refv,
                relative: mc / refv - 1.0,
                z: (mc - refv) / r.std_se()?,
            })
        })
        .max_by(|a, b| a.relative.abs().total_cmp(&b.relative.abs()))
}

/// Whether `v` lies outside the row's Monte Carlo interval (`None` where
/// either is undefined).
fn outside(r: &Row, v: Option<f64>) -> Option<bool> {
    let v = v?;
    Some(v < r.mc_std_lo_norm? || v > r.mc_std_hi_norm?)
}

fn panel(f: &Fig2, p: Panel) -> PanelFindings {
    let rs = rows(f, p);
    let count = |v: &dyn Fn(&Row) -> Option<f64>, want: Option<bool>| {
        rs.iter()
            .filter(|r| match want {
                Some(w) => outside(r, v(r)) == Some(w),
                None => outside(r, v(r)).is_some(),
            })
            .count()
    };
    let curves = f
        .config
        .az_deg()
        .iter()
        .map(|&az| {
            let c: Vec<&&Row> = rs.iter().filter(|r| r.az_deg == az).collect();
            let finite = || c.iter().filter(|r| r.published_std_norm.is_finite());
            AzimuthCurve {
                az_deg: az,
                cells: c.len(),
                outside_lats: c
                    .iter()
                    .filter(|r| outside(r, Some(r.published_std_norm)) == Some(true))
                    .map(|r| r.lat_deg)
                    .collect(),
                worst_relative: finite()
                    .filter_map(|r| Some((r.mc_std_norm? / r.published_std_norm - 1.0).abs()))
                    .fold(0.0, f64::max),
                worst_published_over_mc: finite()
                    .filter_map(|r| Some(r.published_std_norm / r.mc_std_norm?))
                    .fold(0.0, f64::max),
            }
        })
        .collect();
    PanelFindings {
        panel: p,
        cells: rs.len(),
        trials: rs.iter().map(|r| r.trials).sum(),
        undefined: rs.iter().map(|r| r.undefined).sum(),
        widest_half_ci: rs
            .iter()
            .filter_map(|r| Some((r.mc_std_hi_norm? - r.mc_std_lo_norm?) / (2.0 * r.mc_std_norm?)))
            .fold(0.0, f64::max),
        published_vs_first_order: rs
            .iter()
            .filter(|r| r.published_std_norm.is_finite())
            .filter_map(|r| Some((r.published_std_norm / r.first_order_std_norm? - 1.0).abs()))
            .fold(0.0, f64::max),
        largest_from_published: largest(&rs, |r| Some(r.published_std_norm)),
        largest_from_first_order: largest(&rs, |r| r.first_order_std_norm),
        published_diverges: rs
            .iter()
            .filter(|r| !r.published_std_norm.is_finite())
            .map(|r| (r.lat_deg, r.az_deg, r.mc_std_norm.unwrap_or(f64::NAN)))
            .collect(),
        published_outside: count(&|r| Some(r.published_std_norm), Some(true)),
        first_order_outside: count(&|r| r.first_order_std_norm, Some(true)),
        first_order_defined: count(&|r| r.first_order_std_norm, None),
        curves,
    }
}

fn extremes(v: &[f64]) -> (f64, f64) {
    v.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        })
}

fn min_sigma<'a>(rs: &[&'a Row]) -> Option<&'a Row> {
    rs.iter()
        .copied()
        .filter(|r| r.mc_std_norm.is_some())
        .min_by(|x, y| {
            x.mc_std_norm
                .unwrap_or(0.0)
                .total_cmp(&y.mc_std_norm.unwrap_or(0.0))
        })
}

fn sigma(r: &Row) -> f64 {
    r.mc_std_norm.unwrap_or(f64::NAN)
}

fn claims(f: &Fig2) -> Claims {
    let cfg: &Fig2Config = &f.config;
    let (lat0, lat_top) = extremes(cfg.lat_deg());
    let (az_min, az_max) = extremes(cfg.az_deg());
    let mut azimuth = Vec::new();
    let a = rows(f, Panel::A);
    if let (Some(m), Some(e)) = (min_sigma(&a), at(f, Panel::A, lat0, az_max)) {
        // The minimum over a flat-bottomed surface moves with Monte Carlo
        // noise: the claim holds if it is at the largest azimuth and the
        // equator cell is within 3 standard errors of it.
        let gap = sigma(e) - sigma(m);
        let se = e
            .std_se()
            .unwrap_or(f64::NAN)
            .hypot(m.std_se().unwrap_or(f64::NAN));
        azimuth.push(Claim {
            holds: m.az_deg == az_max && gap <= 3.0 * se,
            evidence: Evidence::SmallestNearEquator {
                min: (m.lat_deg, m.az_deg, sigma(m)),
                equator: (lat0, az_max, sigma(e)),
                gap_se: gap / se,
                first_order: e.first_order_std_norm.unwrap_or(f64::NAN),
            },
        });
    }
    let elsewhere: Vec<f64> = cfg
        .lat_deg()
        .iter()
        .copied()
        .filter(|&lat| {
            a.iter()
                .filter(|r| r.lat_deg == lat && r.mc_std_norm.is_some())
                .max_by(|x, y| sigma(x).total_cmp(&sigma(y)))
                .is_some_and(|b| b.az_deg != az_min)
        })
        .collect();
    azimuth.push(Claim {
        holds: elsewhere.is_empty(),
        evidence: Evidence::LargestAtZero {
            az_deg: az_min,
            lats: cfg.lat_deg().len(),
            elsewhere,
        },
    });
    if let (Some(lo), Some(hi)) = (
        at(f, Panel::A, lat0, az_min),
        at(f, Panel::A, lat_top, az_min),
    ) {
        let growth = sigma(hi) / sigma(lo);
        let monotone = cfg.az_deg().iter().all(|&az| {
            let c: Vec<f64> = a
                .iter()
                .filter(|r| r.az_deg == az)
                .filter_map(|r| r.mc_std_norm)
                .collect();
            c.windows(2).all(|w| w[1] > w[0] * 0.99)
        });
        azimuth.push(Claim {
            holds: monotone && growth > 5.0,
            evidence: Evidence::GrowsTowardsPole {
                az_deg: az_min,
                low: (lat0, sigma(lo)),
                high: (lat_top, sigma(hi)),
                sec_growth: lat0.to_radians().cos() / lat_top.to_radians().cos(),
                monotone,
            },
        });
    }
    let mut latitude = Vec::new();
    let b = rows(f, Panel::B);
    if let Some(m) = min_sigma(&b) {
        // A finer first-order search over A at the polar edge of the grid.
        let fine_min = (0..=900)
            .map(|i| f64::from(i) / 10.0)
            .filter_map(|az| Some((az, first_order_at(cfg, Panel::B, m.lat_deg, az)?)))
            .min_by(|x, y| x.1.total_cmp(&y.1));
        latitude.push(Claim {
            holds: m.az_deg == az_min && m.lat_deg == lat_top,
            evidence: Evidence::SmallestPolarAtZero {
                min: (m.lat_deg, m.az_deg, sigma(m)),
                fine_min,
                first_order_at_zero: first_order_at(cfg, Panel::B, m.lat_deg, 0.0),
            },
        });
    }
    if let (Some(lo), Some(hi)) = (
        at(f, Panel::B, lat0, az_min),
        at(f, Panel::B, lat_top, az_min),
    ) {
        let g = sigma(lo) / sigma(hi);
        latitude.push(Claim {
            holds: g > 1.0 && g < 3.0,
            evidence: Evidence::ModerateGrowth {
                high: (lat_top, sigma(hi)),
                low: (lat0, sigma(lo)),
            },
        });
    }
    let eq: Vec<&&Row> = b.iter().filter(|r| r.lat_deg == lat0).collect();
    let mc: Vec<f64> = eq.iter().filter_map(|r| r.mc_std_norm).collect();
    let mc_range = extremes(&mc);
    latitude.push(Claim {
        holds: mc_range.1 / mc_range.0 > 2.0,
        evidence: Evidence::CriticalAtEquator {
            lat_deg: lat0,
            mc_range,
            first_order: 1.5f64.sqrt(),
            published: eq
                .iter()
                .map(|r| (r.az_deg, r.published_std_norm))
                .collect(),
        },
    });
    let sign_of_azimuth = first_order_at(cfg, Panel::B, 45.0, 90.0)
        .zip(first_order_at(cfg, Panel::B, 45.0, -90.0))
        .map(|(p, m)| (p, m, Panel::B.published(45.0, 90.0, cfg.c_published())));
    Claims {
        azimuth,
        latitude,
        sign_of_azimuth,
    }
}

/// The 95 % band of `χ²/dof` for `dof` degrees of freedom, normal approximation.
fn chi2_band(dof: usize) -> f64 {
    crate::num::stats::Z_975 * (2.0 / dof as f64).sqrt()
}

fn means(f: &Fig2) -> MeanFindings {
    let all = mean_check(f.rows.iter().enumerate(), 0);
    let panels = Panel::BOTH
        .iter()
        .map(|&p| {
            let c = mean_check(f.rows.iter().enumerate().filter(|(_, r)| r.figure == p), 3);
            (p, c)
        })
        .collect();
    let r0 = f.config.noise_ratio();
    let share = |r: &Row| {
        Some(r.second_order_mean_norm?.abs() / r.first_order_std_norm.filter(|&x| x > 0.0)?)
    };
    let count = |t: f64| {
        f.rows
            .iter()
            .filter(|r| share(r).is_some_and(|x| x >= t))
            .count()
    };
    let largest = f
        .rows
        .iter()
        .filter_map(|r| Some((share(r)?, r.figure, r.lat_deg, r.az_deg)))
        .max_by(|a, b| a.0.total_cmp(&b.0));
    let (_, top) = extremes(f.config.lat_deg());
    let thresholds = f
        .config
        .lat_deg()
        .iter()
        .copied()
        .filter(|&l| l % 15.0 == 0.0 || l == top || (l >= 75.0 && l % 5.0 == 0.0))
        .map(|lat| {
            let mut levels = [None; 4];
            for (i, (p, t)) in Panel::BOTH
                .iter()
                .flat_map(|&p| [(p, 0.01), (p, 0.1)])
                .enumerate()
            {
                levels[i] = f
                    .rows
                    .iter()
                    .filter(|r| r.figure == p && r.lat_deg == lat)
                    .filter_map(|r| Some((bias_reaches(r, r0, t)?, r.az_deg)))
                    .min_by(|a, b| a.0.total_cmp(&b.0));
            }
            BiasThreshold {
                lat_deg: lat,
                levels,
            }
        })
        .collect();
    MeanFindings {
        band: chi2_band(all.cells),
        panels,
        all,
        over_1_and_10_percent: (count(0.01), count(0.1)),
        largest,
        thresholds,
    }
}

fn validity(f: &Fig2, p: Panel) -> ValidityFindings {
    let vs: Vec<_> = f.validity.iter().filter(|v| v.figure == p).collect();
    let first_departure = vs
        .iter()
        .filter_map(|v| Some((v, v.departs_at?)))
        .min_by(|a, b| {
            a.1.total_cmp(&b.1)
                .then(b.0.lat_deg.total_cmp(&a.0.lat_deg))
        })
        .map(|(v, x)| (x, v.lat_deg, v.az_deg, v.ratio_there));
    ValidityFindings {
        panel: p,
        first_departure,
        never: vs.iter().filter(|v| v.departs_at.is_none()).count(),
    }
}
