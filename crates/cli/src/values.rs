//! Command-line value types shared by the subcommands: the searches and heuristics as
//! clap value enums (so `--help` lists them), and value parsers that refuse a bad number
//! while parsing, naming the flag (exit 2).

use std::time::Duration;
use tmpnav_task::heuristic::HeuristicKind;
use tmpnav_task::search::SearchKind;

/// `--search`: the task search, in every subcommand.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum TaskSearch {
    /// A*: optimal with an admissible heuristic.
    Astar,
    /// Weighted A* (f = g + w·h).
    Wastar,
    /// Greedy best-first search on h.
    Gbfs,
    /// Greedy best-first search with deferred evaluation and boosted preferred operators.
    LazyGbfs,
}

impl From<TaskSearch> for SearchKind {
    fn from(search: TaskSearch) -> Self {
        match search {
            TaskSearch::Astar => SearchKind::AStar,
            TaskSearch::Wastar => SearchKind::WeightedAStar,
            TaskSearch::Gbfs => SearchKind::Greedy,
            TaskSearch::LazyGbfs => SearchKind::LazyGreedy,
        }
    }
}

/// `--heuristic`: the task heuristic.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Heuristic {
    /// LM-cut (admissible).
    Lmcut,
    /// h_max (admissible).
    Hmax,
    /// h_FF with helpful actions (not admissible).
    Ff,
    /// h_FF with every action cost plus one: guides where costs are zero (not admissible).
    FfPlusOne,
    /// LAMA (gbfs and lazy-gbfs only): h_FF with costs plus one and the landmark count in
    /// four alternating queues with preferred operators (not admissible).
    Lama,
    /// 0 everywhere (admissible).
    Blind,
}

impl From<Heuristic> for HeuristicKind {
    fn from(heuristic: Heuristic) -> Self {
        match heuristic {
            Heuristic::Lmcut => HeuristicKind::LmCut,
            Heuristic::Hmax => HeuristicKind::HMax,
            Heuristic::Ff => HeuristicKind::Ff,
            Heuristic::FfPlusOne => HeuristicKind::FfPlusOne,
            Heuristic::Lama => HeuristicKind::Lama,
            Heuristic::Blind => HeuristicKind::Blind,
        }
    }
}

/// `--motion-search` of `tmpnav plan`: the roadmap search of the belief plugins.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum MotionSearch {
    /// The paper's breadth-first search (the baseline).
    Bfs,
    /// Label-correcting search over non-dominated (cost, Σ) labels.
    Exact,
}

impl MotionSearch {
    /// The value of the plugins' `search` parameter.
    pub fn as_param(self) -> &'static str {
        match self {
            MotionSearch::Bfs => "bfs",
            MotionSearch::Exact => "exact",
        }
    }
}

/// A positive, finite number of seconds (`--time-limit`, `--plugin-timeout`).
pub fn positive_seconds(text: &str) -> Result<Duration, String> {
    let seconds = positive(text)?;
    Duration::try_from_secs_f64(seconds).map_err(|e| format!("{text}: {e}"))
}

/// A positive, finite number (`--density`, `--eta`).
pub fn positive(text: &str) -> Result<f64, String> {
    let value: f64 = text
        .trim()
        .parse()
        .map_err(|_| format!("`{text}` is not a number"))?;
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(format!("must be a positive finite number (got {text})"))
    }
}

/// The weight of weighted A*: a finite number of at least 1.
pub fn weight(text: &str) -> Result<f64, String> {
    let value: f64 = text
        .trim()
        .parse()
        .map_err(|_| format!("`{text}` is not a number"))?;
    if value.is_finite() && value >= 1.0 {
        Ok(value)
    } else {
        Err(format!("must be at least 1 (got {text})"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_refused_while_parsing() {
        assert_eq!(positive_seconds("1.5"), Ok(Duration::from_millis(1500)));
        for bad in ["0", "-1", "nan", "inf", "x", ""] {
            assert!(positive_seconds(bad).is_err(), "{bad}");
            assert!(positive(bad).is_err(), "{bad}");
        }
        assert_eq!(weight("1"), Ok(1.0));
        for bad in ["0.5", "nan", "inf", "two"] {
            assert!(weight(bad).is_err(), "{bad}");
        }
    }
}
