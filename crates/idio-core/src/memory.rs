//! RM: the probabilistic controller the paper's discussion asks for, an extension outside the
//! paper's protocol (`docs/model.md`, "RM"). It keeps a usage memory in place of I_D's
//! concentrations and, when it does not execute alpha, draws the alternative from a softmax of
//! the memory, the strength of match S1 (Eq. 6) and the similarity of each antibody's motor
//! command to alpha's, at separate stall and free mu rates (R7-R9's stall condition).

use crate::antibody::{ANTIBODIES, MotorCommand, N, Speed, Turn, VARIABLE_TURN_CAP_DEG};
use crate::error::{Error, check_range};
use crate::network::NetworkParams;

/// I_D's idiotypic difference rate in R7-R9's stall condition (antigen 5 or 6 presenting now
/// or at the previous iteration), percent: the mean over 48 I_D runs on M1 (24 from D1, 24
/// from D2) as `scripts/id_difference_rates.py` measures it (`docs/model.md`, "RM").
pub const ID_MU_STALL_M1: f64 = 30.75;
/// I_D's idiotypic difference rate outside R7-R9's stall condition, percent, measured with
/// [`ID_MU_STALL_M1`].
pub const ID_MU_FREE_M1: f64 = 18.62;

/// The largest weight of a term of the score: at e^100 odds the draw is already an argmax.
pub const MAX_WEIGHT: f64 = 100.0;

/// RM's parameters: its two mu rates and how the alternative is drawn.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct MemoryRule {
    /// Percent chance of not executing alpha in R7-R9's stall condition.
    pub mu_stall: f64,
    /// Percent chance of not executing alpha otherwise.
    pub mu_free: f64,
    /// The usage memory's decay per iteration, in [0, 1]: `m <- decay m + [executed]`.
    pub decay: f64,
    /// The weight of the usage memory in the score.
    pub memory_weight: f64,
    /// The weight of the strength of match S1 in the score.
    pub match_weight: f64,
    /// The weight of the similarity to alpha's motor command in the score.
    pub similarity_weight: f64,
}

/// Optional overrides of RM's parameters (run parameters of the same names; `decay` is
/// `memory_decay`). `None` keeps [`MemoryRule::DEFAULT`]'s value.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MemoryOverrides {
    /// Replaces [`MemoryRule::mu_stall`].
    pub mu_stall: Option<f64>,
    /// Replaces [`MemoryRule::mu_free`].
    pub mu_free: Option<f64>,
    /// Replaces [`MemoryRule::decay`] (the run parameter `memory_decay`).
    pub decay: Option<f64>,
    /// Replaces [`MemoryRule::memory_weight`].
    pub memory_weight: Option<f64>,
    /// Replaces [`MemoryRule::match_weight`].
    pub match_weight: Option<f64>,
    /// Replaces [`MemoryRule::similarity_weight`].
    pub similarity_weight: Option<f64>,
}

impl MemoryOverrides {
    /// The name of the first memory parameter given (the mu rates are not among them: they
    /// are R7-R9's too), for errors naming it.
    pub fn first_memory_parameter(&self) -> Option<&'static str> {
        [
            ("memory_decay", self.decay),
            ("memory_weight", self.memory_weight),
            ("match_weight", self.match_weight),
            ("similarity_weight", self.similarity_weight),
        ]
        .into_iter()
        .find_map(|(name, value)| value.map(|_| name))
    }
}

impl MemoryRule {
    /// The defaults: I_D's measured difference rates, the memory decaying as an unstimulated
    /// concentration does in Eq. (11) (by 1 - k2 per iteration, k2 the paper's 0.05), and
    /// every weight 1 (no term favoured over another).
    pub const DEFAULT: MemoryRule = MemoryRule {
        mu_stall: ID_MU_STALL_M1,
        mu_free: ID_MU_FREE_M1,
        decay: 1.0 - NetworkParams::PAPER.k2,
        memory_weight: 1.0,
        match_weight: 1.0,
        similarity_weight: 1.0,
    };

    /// This rule with the given values replaced (validated).
    pub fn with(self, o: &MemoryOverrides) -> Result<MemoryRule, Error> {
        let rule = MemoryRule {
            mu_stall: o.mu_stall.unwrap_or(self.mu_stall),
            mu_free: o.mu_free.unwrap_or(self.mu_free),
            decay: o.decay.unwrap_or(self.decay),
            memory_weight: o.memory_weight.unwrap_or(self.memory_weight),
            match_weight: o.match_weight.unwrap_or(self.match_weight),
            similarity_weight: o.similarity_weight.unwrap_or(self.similarity_weight),
        };
        rule.validate()?;
        Ok(rule)
    }

    /// The mu rates are percentages in [0, 100], the decay a share in [0, 1] (1 never
    /// forgets: the memory counts every past use), each weight in [0, 100].
    pub fn validate(&self) -> Result<(), Error> {
        check_range("mu_stall", self.mu_stall, 0.0, 100.0, "must be in [0, 100] (percent)")?;
        check_range("mu_free", self.mu_free, 0.0, 100.0, "must be in [0, 100] (percent)")?;
        check_range("memory_decay", self.decay, 0.0, 1.0, "must be in [0, 1] (the share of the memory kept)")?;
        for (name, w) in [
            ("memory_weight", self.memory_weight),
            ("match_weight", self.match_weight),
            ("similarity_weight", self.similarity_weight),
        ] {
            check_range(name, w, 0.0, MAX_WEIGHT, "must be in [0, 100]")?;
        }
        Ok(())
    }

    /// The mu rate in force, percent.
    pub fn mu(&self, stall_condition: bool) -> f64 {
        if stall_condition { self.mu_stall } else { self.mu_free }
    }
}

/// The usage memory: a decaying trace of each antibody's past execution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UsageMemory {
    trace: [f64; N],
}

impl Default for UsageMemory {
    fn default() -> Self {
        UsageMemory::new()
    }
}

impl UsageMemory {
    /// No antibody used yet: every trace 0.
    pub const fn new() -> Self {
        UsageMemory { trace: [0.0; N] }
    }

    /// Each antibody's decayed count of past executions.
    pub fn trace(&self) -> &[f64; N] {
        &self.trace
    }

    /// After antibody `executed` ran: m_i <- decay m_i + [i = executed].
    pub fn record(&mut self, executed: u8, decay: f64) {
        for (i, m) in self.trace.iter_mut().enumerate() {
            *m = decay * *m + if i == executed as usize { 1.0 } else { 0.0 };
        }
    }
}

/// The spans of Table 2's motor commands: linear speeds (m/s) and angular speeds (rad/s),
/// the variable turns reaching their cap either way.
fn command_spans() -> (f64, f64) {
    let cap = VARIABLE_TURN_CAP_DEG;
    let (mut v_lo, mut v_hi, mut w_lo, mut w_hi) = (f64::INFINITY, f64::NEG_INFINITY, -cap, cap);
    for a in &ANTIBODIES {
        let v = Speed::metres_per_second(a.speed);
        v_lo = v_lo.min(v);
        v_hi = v_hi.max(v);
        if let Turn::Fixed(deg) = a.turn {
            w_lo = w_lo.min(deg);
            w_hi = w_hi.max(deg);
        }
    }
    (v_hi - v_lo, (w_hi - w_lo).to_radians())
}

/// The similarity of each antibody's motor command to alpha's, in [0, 1]: one minus their
/// distance in the (v, w) plane, each axis divided by the span of Table 2's commands on it and
/// the distance by sqrt(2) (the largest it can be). Alpha's own similarity is 1.
pub fn similarity(commands: &[MotorCommand; N], alpha: u8) -> [f64; N] {
    let (v_span, w_span) = command_spans();
    let a = commands[alpha as usize];
    core::array::from_fn(|i| {
        let dv = (commands[i].linear - a.linear) / v_span;
        let dw = (commands[i].angular - a.angular) / w_span;
        (1.0 - crate::math::sqrt(dv * dv + dw * dw) / core::f64::consts::SQRT_2).clamp(0.0, 1.0)
    })
}

/// `values[i] / max` over the candidates (every antibody but alpha); all 0 when that maximum
/// is not positive.
fn over_candidates(values: &[f64; N], alpha: usize) -> [f64; N] {
    let top = (0..N).filter(|&j| j != alpha).map(|j| values[j]).fold(0.0, f64::max);
    core::array::from_fn(|i| if i == alpha || top <= 0.0 { 0.0 } else { values[i] / top })
}

/// The probability of each antibody being drawn as the alternative to alpha: 0 for alpha, and
/// for every other antibody i
///
/// `p_i = exp(score_i) / sum_{j != alpha} exp(score_j)`, with
/// `score_i = memory_weight * m_i / max m + match_weight * S1_i / max S1 + similarity_weight * a_i`,
///
/// the maxima over the candidates (a term is 0 when its maximum is 0) and a_i from
/// [`similarity`]. Every weight 0 draws uniformly, as R1 does.
pub fn alternative_probabilities(
    alpha: u8,
    s1: &[f64; N],
    trace: &[f64; N],
    similarity: &[f64; N],
    rule: &MemoryRule,
) -> [f64; N] {
    let a = alpha as usize;
    let (m, s) = (over_candidates(trace, a), over_candidates(s1, a));
    let score: [f64; N] = core::array::from_fn(|i| {
        rule.memory_weight * m[i] + rule.match_weight * s[i] + rule.similarity_weight * similarity[i]
    });
    // Shifted by the largest score so no exponential overflows.
    let top = (0..N).filter(|&j| j != a).map(|j| score[j]).fold(f64::NEG_INFINITY, f64::max);
    let mut p: [f64; N] = core::array::from_fn(|i| if i == a { 0.0 } else { crate::math::exp(score[i] - top) });
    let total: f64 = p.iter().sum();
    for x in p.iter_mut() {
        *x /= total;
    }
    p
}

/// The antibody whose cumulative probability first exceeds `u` in [0, 1), by index; the last
/// antibody with a positive probability when rounding leaves `u` past the total.
pub fn draw(probabilities: &[f64; N], u: f64) -> u8 {
    let mut rest = u;
    let mut last = 0;
    for (i, &p) in probabilities.iter().enumerate() {
        if p > 0.0 {
            last = i as u8;
            if rest < p {
                return last;
            }
            rest -= p;
        }
    }
    last
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    const FLAT: [f64; N] = [1.0; N];

    fn rule(memory_weight: f64, match_weight: f64, similarity_weight: f64) -> MemoryRule {
        MemoryRule { memory_weight, match_weight, similarity_weight, ..MemoryRule::DEFAULT }
    }

    fn argmax(p: &[f64; N]) -> usize {
        (0..N).fold(0, |best, i| if p[i] > p[best] { i } else { best })
    }

    #[test]
    fn every_weight_zero_draws_uniformly_and_never_alpha() {
        let p = alternative_probabilities(3, &FLAT, &FLAT, &FLAT, &rule(0.0, 0.0, 0.0));
        assert_eq!(p[3], 0.0);
        for (i, &x) in p.iter().enumerate().filter(|&(i, _)| i != 3) {
            assert!((x - 1.0 / 15.0).abs() < 1e-12, "{i}: {x}");
        }
        assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn the_memory_weight_moves_the_choice_to_the_most_used() {
        let mut trace = [0.0; N];
        trace[7] = 3.0;
        trace[2] = 1.0;
        // S1 favours 9 a little, similarity is flat.
        let mut s1 = FLAT;
        s1[9] = 1.5;
        let without = alternative_probabilities(0, &s1, &trace, &FLAT, &rule(0.0, 1.0, 1.0));
        let with = alternative_probabilities(0, &s1, &trace, &FLAT, &rule(4.0, 1.0, 1.0));
        assert_eq!(argmax(&without), 9);
        assert_eq!(argmax(&with), 7);
        assert!(with[7] > without[7] && with[9] < without[9]);
        // Some past use counts for more than none.
        assert!(with[2] > with[5]);
        // The memory of alpha itself does not count: only the candidates are compared.
        let mut alpha_used = trace;
        alpha_used[0] = 100.0;
        assert_eq!(alternative_probabilities(0, &s1, &alpha_used, &FLAT, &rule(4.0, 1.0, 1.0)), with);
    }

    #[test]
    fn the_match_weight_moves_the_choice_to_the_best_match() {
        let mut s1 = [0.5; N];
        s1[12] = 1.0;
        s1[4] = 0.6;
        let mut trace = [0.0; N];
        trace[4] = 1.0;
        let low = alternative_probabilities(1, &s1, &trace, &FLAT, &rule(1.0, 0.0, 0.0));
        let high = alternative_probabilities(1, &s1, &trace, &FLAT, &rule(1.0, 5.0, 0.0));
        assert_eq!(argmax(&low), 4);
        assert_eq!(argmax(&high), 12);
        assert!(high[12] > low[12]);
    }

    #[test]
    fn the_similarity_weight_moves_the_choice_toward_alpha_s_command() {
        // Fast centre (3) against fast left 15 (4, near) and reverse spin (0, far).
        let cmd = |v: f64, w_deg: f64| MotorCommand { linear: v, angular: w_deg.to_radians() };
        let mut commands = [cmd(-0.15, 90.0); N];
        commands[3] = cmd(1.0, 0.0);
        commands[4] = cmd(1.0, 15.0);
        commands[0] = cmd(-0.15, -90.0);
        let sim = similarity(&commands, 3);
        assert_eq!(sim[3], 1.0);
        assert!(sim[4] > 0.9 && sim[0] < 0.5 && sim[4] > sim[5]);
        let mut s1 = [0.5; N];
        s1[0] = 1.0;
        let low = alternative_probabilities(3, &s1, &[0.0; N], &sim, &rule(0.0, 1.0, 0.0));
        let high = alternative_probabilities(3, &s1, &[0.0; N], &sim, &rule(0.0, 1.0, 5.0));
        assert_eq!(argmax(&low), 0);
        assert_eq!(argmax(&high), 4);
    }

    #[test]
    fn similarity_spans_table_2() {
        // The two ends of Table 2: full speed straight on against reverse at the turn cap.
        let cmd = |v: f64, w_deg: f64| MotorCommand { linear: v, angular: w_deg.to_radians() };
        let mut commands = [cmd(2.0, 90.0); N];
        commands[1] = cmd(-0.15, -90.0);
        let sim = similarity(&commands, 0);
        assert!(sim[1].abs() < 1e-12, "{}", sim[1]);
        assert_eq!(command_spans().0, 2.15);
    }

    #[test]
    fn the_memory_decays_and_counts_each_use() {
        let mut m = UsageMemory::new();
        m.record(5, 0.5);
        m.record(5, 0.5);
        m.record(2, 0.5);
        assert_eq!(m.trace()[5], 0.75);
        assert_eq!(m.trace()[2], 1.0);
        assert_eq!(m.trace()[0], 0.0);
        let mut all = UsageMemory::new();
        for _ in 0..4 {
            all.record(1, 1.0);
        }
        assert_eq!(all.trace()[1], 4.0);
    }

    #[test]
    fn draw_follows_the_cumulative_probabilities() {
        let mut p = [0.0; N];
        p[2] = 0.25;
        p[6] = 0.75;
        assert_eq!(draw(&p, 0.0), 2);
        assert_eq!(draw(&p, 0.2499), 2);
        assert_eq!(draw(&p, 0.25), 6);
        assert_eq!(draw(&p, 0.999_999), 6);
        assert_eq!(draw(&p, 1.0), 6); // rounding past the total
    }

    #[test]
    fn validation_names_the_parameter() {
        let bad = [
            (MemoryOverrides { mu_stall: Some(101.0), ..Default::default() }, "mu_stall"),
            (MemoryOverrides { mu_free: Some(-1.0), ..Default::default() }, "mu_free"),
            (MemoryOverrides { decay: Some(1.5), ..Default::default() }, "memory_decay"),
            (MemoryOverrides { memory_weight: Some(f64::NAN), ..Default::default() }, "memory_weight"),
            (MemoryOverrides { match_weight: Some(-0.1), ..Default::default() }, "match_weight"),
            (MemoryOverrides { similarity_weight: Some(101.0), ..Default::default() }, "similarity_weight"),
        ];
        for (o, name) in bad {
            let e = MemoryRule::DEFAULT.with(&o).unwrap_err().to_string();
            assert!(e.contains(name), "{e}");
        }
        MemoryRule::DEFAULT.validate().unwrap();
        let edges = MemoryOverrides {
            mu_stall: Some(0.0),
            mu_free: Some(100.0),
            decay: Some(1.0),
            memory_weight: Some(MAX_WEIGHT),
            match_weight: Some(0.0),
            similarity_weight: Some(0.0),
        };
        assert!(MemoryRule::DEFAULT.with(&edges).is_ok());
        assert_eq!(MemoryOverrides::default().first_memory_parameter(), None);
        let o = MemoryOverrides { match_weight: Some(1.0), mu_stall: Some(1.0), ..Default::default() };
        assert_eq!(o.first_memory_parameter(), Some("match_weight"));
    }
}
