//! The idiotypic network of Section 2: Eqs. (6)-(13) with the project's fixed readings
//! (`docs/model.md`): G as Eq. (3) defines it, H_i = 1 for competing antibodies
//! (i != alpha, S1 > 0), the sums of Eqs. (7)-(8) over all L antigens, concentrations
//! clamped at 0 then rescaled to total N, all reset to 1 if every one reaches 0, and ties
//! of every argmax to the lowest index. Each reading has its alternatives in
//! [`crate::variant::Variants`].

use crate::antibody::N;
use crate::antigen::{AntigenSet, L};
use crate::error::{Error, check_range};
use crate::idiotope::IDIOTOPE;
use crate::paratope::Paratope;
use crate::rng::{Stream, StreamRng, stream_rng, uniform01};
use crate::variant::{Competitors, ConcentrationTotal, IdiotypicSums, Switch, Ties, Variants};

/// G for the dominant antigen when the antibody's paratope entry for it is positive.
pub const G_DOMINANT: f64 = 2.0;
/// G for every other presenting antigen.
pub const G_OTHER: f64 = 0.25;
/// Every concentration starts at (and resets to) this value.
pub const INITIAL_CONCENTRATION: f64 = 1.0;
/// The total of all concentrations after Eq. (13)'s normalisation: N clones.
pub const TOTAL_CONCENTRATION: f64 = N as f64 * INITIAL_CONCENTRATION;

/// The largest value accepted for b and k1 (keeps every concentration finite: after
/// Eq. (13) each is at most N).
pub const MAX_PARAM_MAGNITUDE: f64 = 1e9;

/// The constants of Eq. (11).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct NetworkParams {
    /// Rate constant b.
    pub b: f64,
    /// Suppression-stimulation balance k1.
    pub k1: f64,
    /// Natural death rate k2.
    pub k2: f64,
}

impl NetworkParams {
    /// The paper's I_D: b = 80, k1 = 0.65, k2 = 0.05.
    pub const PAPER: NetworkParams = NetworkParams { b: 80.0, k1: 0.65, k2: 0.05 };

    /// The ranges of Farmer's constants: the rate b and the balance k1 are in [0, 1e9] (a
    /// negative rate or a suppression that stimulates makes no sense in Eq. 11), the death
    /// rate k2 is a share of the clones dying per iteration, in [0, 1].
    pub fn validate(&self) -> Result<(), Error> {
        check_range("b", self.b, 0.0, MAX_PARAM_MAGNITUDE, "must be in [0, 1e9]")?;
        check_range("k1", self.k1, 0.0, MAX_PARAM_MAGNITUDE, "must be in [0, 1e9]")?;
        check_range("k2", self.k2, 0.0, 1.0, "must be in [0, 1] (a share of the clones dying per iteration)")
    }
}

impl Default for NetworkParams {
    fn default() -> Self {
        NetworkParams::PAPER
    }
}

/// Concentrations at the start of a run.
pub const fn initial_concentrations() -> [f64; N] {
    [INITIAL_CONCENTRATION; N]
}

// Here, not beside the variant: the totals count the network's N antibodies, and the variants
// stay below the antibodies that read them.
impl Variants {
    /// The total of the concentrations after Eq. (13).
    pub fn total_concentration(&self) -> f64 {
        match self.concentration_total {
            ConcentrationTotal::N => N as f64,
            ConcentrationTotal::One => 1.0,
        }
    }

    /// The concentrations a run starts with (and resets to): the total spread evenly.
    pub fn initial_concentrations(&self) -> [f64; N] {
        [self.total_concentration() / N as f64; N]
    }
}

/// Every intermediate of one network iteration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NetworkStep {
    /// The dominant antigen the iteration ran on.
    pub dominant: u8,
    /// Alpha: the best S1 (Eq. 6).
    pub alpha: u8,
    /// Beta: the antibody of the highest concentration after this iteration (Eq. 12), the
    /// one I_D executes.
    pub beta: u8,
    /// S1 of every antibody: its match to the dominant antigen (Eq. 6).
    pub s1: [f64; N],
    /// S2 of every antibody: Eq. (7)'s suppression.
    pub s2: [f64; N],
    /// S3 of every antibody: Eq. (8)'s stimulation.
    pub s3: [f64; N],
    /// Sg of every antibody: S1 - k1 S2 + S3 (Eq. 9).
    pub sg: [f64; N],
    /// The normalised concentrations C_{t+1}, total N.
    pub concentrations: [f64; N],
}

/// Eq. (6)'s S1 for every antibody: sum_j P[i, j] G(x_i)_j.
#[inline]
pub fn strength_of_match(p: &Paratope, presenting: AntigenSet, dominant: u8) -> [f64; N] {
    let d = dominant as usize;
    let mut s1 = [0.0; N];
    for (i, s) in s1.iter_mut().enumerate() {
        let row = &p.rows()[i];
        let mut sum = 0.0;
        for j in presenting.iter() {
            let j = j as usize;
            // Eq. (3): G is 0 for the dominant antigen when P[i, d] = 0.
            let g = if j == d { if row[d] > 0.0 { G_DOMINANT } else { 0.0 } } else { G_OTHER };
            sum += row[j] * g;
        }
        *s = sum;
    }
    s1
}

/// The index of the largest value, ties to the lowest index.
#[inline]
pub fn argmax(values: &[f64; N]) -> u8 {
    let mut best = 0;
    for i in 1..N {
        if values[i] > values[best] {
            best = i;
        }
    }
    best as u8
}

/// Antibodies ranked by S1, best first, ties to the lowest index.
#[inline]
pub fn rank(s1: &[f64; N]) -> [u8; N] {
    let mut order: [u8; N] = core::array::from_fn(|i| i as u8);
    // Insertion sort: stable, allocation-free and fast for sixteen entries.
    for k in 1..N {
        let mut m = k;
        while m > 0 && s1[order[m] as usize] > s1[order[m - 1] as usize] {
            order.swap(m, m - 1);
            m -= 1;
        }
    }
    order
}

/// One iteration of the network on explicit inputs, with the documented model's readings.
/// `concentrations` must be finite and non-negative; `presenting` must hold at least one
/// antigen (its dominant is chosen by Table 1's priorities).
pub fn network_step(
    p: &Paratope,
    concentrations: &[f64; N],
    presenting: AntigenSet,
    params: &NetworkParams,
) -> Result<NetworkStep, Error> {
    network_step_with(p, concentrations, presenting, params, &Variants::DEFAULT, 0)
}

/// [`network_step`] under `variants`; `seed` keys the choice stream random tie-breaks draw
/// from (unused otherwise).
pub fn network_step_with(
    p: &Paratope,
    concentrations: &[f64; N],
    presenting: AntigenSet,
    params: &NetworkParams,
    variants: &Variants,
    seed: u64,
) -> Result<NetworkStep, Error> {
    params.validate()?;
    variants.validate()?;
    for (index, &value) in concentrations.iter().enumerate() {
        if !value.is_finite() || value < 0.0 {
            let reason = if value.is_finite() { "must not be negative" } else { "must be finite" };
            return Err(Error::InvalidConcentration { index, value, reason });
        }
    }
    let dominant = presenting.dominant().ok_or(Error::NoAntigen)?;
    let s1 = strength_of_match(p, presenting, dominant);
    let mut rng = stream_rng(seed, Stream::Choice);
    let mut pick = |count: usize| pick_tied(&mut rng, count);
    let mut tie = TieBreak::new(variants.ties, &mut pick);
    let alpha = tie.argmax(&s1);
    let step = iterate(p, concentrations, presenting, dominant, s1, alpha, params, variants, &mut tie);
    // Finite inputs can still overflow (C_i C_alpha at 1e308): refuse rather than return inf.
    let outputs = [
        ("S1", &step.s1),
        ("S2", &step.s2),
        ("S3", &step.s3),
        ("Sg", &step.sg),
        ("concentrations", &step.concentrations),
    ];
    for (quantity, values) in outputs {
        if let Some(index) = values.iter().position(|v| !v.is_finite()) {
            return Err(Error::Overflow { quantity, index });
        }
    }
    Ok(step)
}

/// A uniform index in `0..count` from the choice stream.
pub(crate) fn pick_tied(rng: &mut StreamRng, count: usize) -> usize {
    ((uniform01(rng) * count as f64) as usize).min(count - 1)
}

/// How an argmax breaks ties: the lowest index, or uniformly through `pick` (which draws
/// only when there is a tie, so the default draws nothing).
pub(crate) struct TieBreak<'a> {
    ties: Ties,
    pick: &'a mut dyn FnMut(usize) -> usize,
}

impl<'a> TieBreak<'a> {
    pub(crate) fn new(ties: Ties, pick: &'a mut dyn FnMut(usize) -> usize) -> Self {
        TieBreak { ties, pick }
    }

    pub(crate) fn argmax(&mut self, values: &[f64; N]) -> u8 {
        let lowest = argmax(values);
        if self.ties == Ties::Lowest {
            return lowest;
        }
        let top = values[lowest as usize];
        let count = values.iter().filter(|&&v| v == top).count();
        if count < 2 {
            return lowest;
        }
        let k = (self.pick)(count);
        values.iter().enumerate().filter(|(_, v)| **v == top).nth(k).map_or(lowest, |(i, _)| i as u8)
    }
}

/// Whether antibody `i` matches the dominant antigen (the `competitors = matching` set H):
/// its paratope entry for `d` is the largest of its row over the presenting antigens.
fn matches_dominant(row: &[f64; L], presenting: AntigenSet, d: usize) -> bool {
    presenting.iter().all(|j| row[j as usize] <= row[d])
}

/// The network iteration proper, from the S1 of Eq. (6) and its alpha already computed
/// (inputs validated).
#[inline]
#[allow(clippy::too_many_arguments)]
pub(crate) fn iterate(
    p: &Paratope,
    c_carried: &[f64; N],
    presenting: AntigenSet,
    dominant: u8,
    s1: [f64; N],
    alpha: u8,
    params: &NetworkParams,
    variants: &Variants,
    tie: &mut TieBreak<'_>,
) -> NetworkStep {
    let alpha = alpha as usize;
    let rows = p.rows();
    let initial = variants.initial_concentrations();
    let c = if variants.memory == Switch::On { c_carried } else { &initial };
    let c_alpha = c[alpha];
    let all = variants.idiotypic_sums == IdiotypicSums::All;
    let d = dominant as usize;
    let mut s2 = [0.0; N];
    let mut s3 = [0.0; N];
    let mut sg = [0.0; N];
    let mut next = [0.0; N];
    let mut total = 0.0;
    for i in 0..N {
        // H_i = 1 only for competing antibodies.
        let competing = i != alpha
            && s1[i] > 0.0
            && (variants.competitors == Competitors::Positive || matches_dominant(&rows[i], presenting, d));
        if competing {
            let mut sup = 0.0;
            let mut stim = 0.0;
            for m in 0..L {
                if !all && !presenting.contains(m as u8) {
                    continue;
                }
                sup += rows[alpha][m] * IDIOTOPE[i][m]; // Eq. (7)
                stim += (1.0 - rows[i][m]) * IDIOTOPE[alpha][m]; // Eq. (8)
            }
            let cc = c[i] * c_alpha;
            s2[i] = sup * cc;
            if variants.stimulation == Switch::On {
                s3[i] = stim * cc;
            }
        }
        sg[i] = s1[i] - params.k1 * s2[i] + s3[i]; // Eq. (9)
        let ci = (c[i] + params.b * sg[i] - params.k2 * c[i]).max(0.0); // Eq. (11), clamped
        next[i] = ci;
        total += ci;
    }
    // Parameters are bounded (see `NetworkParams::validate`), so the total is finite.
    if total > 0.0 {
        let scale = variants.total_concentration() / total; // Eq. (13), rescaled
        for ci in next.iter_mut() {
            *ci *= scale;
        }
    } else {
        next = initial;
    }
    NetworkStep {
        dominant,
        alpha: alpha as u8,
        beta: tie.argmax(&next), // Eq. (12)
        s1,
        s2,
        s3,
        sg,
        concentrations: next,
    }
}
