//! The paper's controller: beam search over the PGM every control period, with the phase-switch
//! margin and the optional stuck evidence (module doc of [`crate::control`]).

use super::*;

/// The PGM controller: beam search -> most probable set `P*`, with the phase-pattern
/// hysteresis described in the module doc and, optionally, the [`StuckEvidence`] rule.
#[derive(Debug, Clone)]
pub struct PgmController<'a> {
    /// The model.
    pub model: &'a PgmModel,
    /// Beam width `K`.
    pub beam_width: usize,
    /// Switch margin (nats); 0 = the paper's plain controller.
    pub switch_margin: f64,
    /// The stuck rule (`None`: off, the paper's controller).
    pub stuck: Option<StuckEvidence>,
    /// Record decoding (`None`: beam search, the paper's): the distinct bin assignments of a
    /// library's records, of which the controller plays the most probable
    /// ([`PgmController::decide_in_library`]).
    pub library: Option<&'a [[usize; NUM_PGM_PARAMS]]>,
    current: Option<PgmParams>,
    /// Periods whose phase pattern changed (since the last reset).
    pub switches: usize,
    /// Times the stuck rule fired (since the last reset).
    pub stuck_events: usize,
    /// Forward speeds of the periods since the last firing (the last `window` kept).
    speeds: Vec<f64>,
    /// Periods left with the stuck evidence.
    hold_left: usize,
}

impl<'a> PgmController<'a> {
    /// A controller with the given beam width and switch margin.
    pub fn new(model: &'a PgmModel, beam_width: usize, switch_margin: f64) -> Self {
        PgmController {
            model,
            beam_width: beam_width.max(1),
            switch_margin: switch_margin.max(0.0),
            stuck: None,
            library: None,
            current: None,
            switches: 0,
            stuck_events: 0,
            speeds: Vec::new(),
            hold_left: 0,
        }
    }

    /// The same controller with the stuck rule `stuck` (`None`: off).
    pub fn with_stuck(mut self, stuck: Option<StuckEvidence>) -> Self {
        self.stuck = stuck;
        self
    }

    /// The same controller decoding whole records of `library` (`None`: beam search).
    pub fn with_library(mut self, library: Option<&'a [[usize; NUM_PGM_PARAMS]]>) -> Self {
        self.library = library;
        self
    }

    /// The distinct bin assignments (first occurrence order) of the records of `dataset` that
    /// `model`'s training kept (fell fraction at most its `max_fell_fraction`): the library
    /// that record decoding chooses from.
    pub fn library_of(model: &PgmModel, dataset: &Dataset) -> Vec<[usize; NUM_PGM_PARAMS]> {
        let mut out: Vec<[usize; NUM_PGM_PARAMS]> = Vec::new();
        let limit = model.report.config.max_fell_fraction;
        for r in dataset
            .records
            .iter()
            .filter(|r| r.robust_fell_fraction() <= limit)
        {
            let b = model.bins_of(&r.pgm);
            if !out.contains(&b) {
                out.push(b);
            }
        }
        out
    }

    /// One decision by record decoding: the assignment of `library` (not empty) with the
    /// highest joint log-probability for `ctx`; with a positive switch margin and parameters
    /// in force, the best assignment with their phase bins unless the best of all beats it by
    /// more than the margin (the same hysteresis as [`PgmController::decide`]). A pure
    /// function of its inputs; ties go to the first assignment.
    pub fn decide_in_library(
        model: &PgmModel,
        ctx: &Context,
        library: &[[usize; NUM_PGM_PARAMS]],
        current: Option<&PgmParams>,
        switch_margin: f64,
    ) -> Decision {
        let lp = model.log_probs_of(ctx, library);
        let argmax = |keep: &dyn Fn(&[usize; NUM_PGM_PARAMS]) -> bool| {
            (0..library.len()).filter(|&i| keep(&library[i])).fold(
                None,
                |best: Option<usize>, i| match best {
                    Some(b) if lp[b] >= lp[i] => Some(b),
                    _ => Some(i),
                },
            )
        };
        let best = argmax(&|_| true).expect("a library with at least one assignment");
        let decision = |i: usize, switched: bool| Decision {
            params: model.params_of(&library[i]),
            log_prob: lp[i],
            switched,
        };
        let Some(cur) = current else {
            return decision(best, false);
        };
        let cur_bins = model.bins_of(cur);
        let same = library[best][var::K1..] == cur_bins[var::K1..];
        if same || switch_margin <= 0.0 {
            return decision(best, !same);
        }
        match argmax(&|b| b[var::K1..] == cur_bins[var::K1..]) {
            Some(kept) if lp[best] <= lp[kept] + switch_margin => decision(kept, false),
            _ => decision(best, true),
        }
    }

    /// Whether this period runs with the stuck evidence, given the body's forward speed now
    /// (advances the rule's state).
    fn stuck_now(&mut self, forward_speed: f64) -> Option<StuckEvidence> {
        let rule = self.stuck?;
        if self.hold_left > 0 {
            self.hold_left -= 1;
            return Some(rule);
        }
        self.speeds.push(forward_speed);
        if self.speeds.len() > rule.window {
            self.speeds.remove(0);
        }
        let mean = self.speeds.iter().sum::<f64>() / self.speeds.len() as f64;
        if self.speeds.len() == rule.window && mean < rule.min_speed {
            self.speeds.clear();
            self.hold_left = rule.hold - 1;
            self.stuck_events += 1;
            return Some(rule);
        }
        None
    }

    /// The parameters in force (the last decision).
    pub fn current(&self) -> Option<PgmParams> {
        self.current
    }

    /// One decision for `ctx` given the parameters in force (`None` at an episode's start):
    /// a pure function of its inputs.
    pub fn decide(
        model: &PgmModel,
        ctx: &Context,
        current: Option<&PgmParams>,
        beam_width: usize,
        switch_margin: f64,
    ) -> Decision {
        let free = model.beam_search(ctx, beam_width);
        let best = &free[0];
        let Some(cur) = current else {
            return Decision {
                params: best.params,
                log_prob: best.log_prob,
                switched: false,
            };
        };
        let cur_bins = model.bins_of(cur);
        let same = best.bins[var::K1..] == cur_bins[var::K1..];
        if same || switch_margin <= 0.0 {
            return Decision {
                params: best.params,
                log_prob: best.log_prob,
                switched: !same,
            };
        }
        let mut ev: Evidence = [None; NUM_PGM_PARAMS];
        for (i, e) in ev.iter_mut().enumerate().skip(var::K1) {
            *e = Some(cur_bins[i]);
        }
        let kept = &model.beam_search_with_evidence(ctx, beam_width, &ev)[0];
        if best.log_prob > kept.log_prob + switch_margin {
            Decision {
                params: best.params,
                log_prob: best.log_prob,
                switched: true,
            }
        } else {
            Decision {
                params: kept.params,
                log_prob: kept.log_prob,
                switched: false,
            }
        }
    }
}

impl Controller for PgmController<'_> {
    fn name(&self) -> &'static str {
        "pgm"
    }

    fn reset(&mut self) {
        self.current = None;
        self.switches = 0;
        self.stuck_events = 0;
        self.speeds.clear();
        self.hold_left = 0;
    }

    fn act_pgm(&mut self, obs: &Observation) -> PgmParams {
        if let Some(rule) = self.stuck_now(obs.velocity_body[0]) {
            let mut ev: Evidence = [None; NUM_PGM_PARAMS];
            ev[var::B] = Some(self.model.binnings[var::B].index(rule.b));
            let best = &self.model.beam_search_with_evidence(
                &self.model.context_of(obs),
                self.beam_width,
                &ev,
            )[0];
            let switched = self
                .current
                .is_some_and(|c| self.model.bins_of(&c)[var::K1..] != best.bins[var::K1..]);
            if switched {
                self.switches += 1;
            }
            self.current = Some(best.params);
            return best.params;
        }
        let ctx = self.model.context_of(obs);
        let d = match self.library {
            Some(lib) if !lib.is_empty() => PgmController::decide_in_library(
                self.model,
                &ctx,
                lib,
                self.current.as_ref(),
                self.switch_margin,
            ),
            _ => PgmController::decide(
                self.model,
                &ctx,
                self.current.as_ref(),
                self.beam_width,
                self.switch_margin,
            ),
        };
        if d.switched {
            self.switches += 1;
        }
        self.current = Some(d.params);
        d.params
    }
}
