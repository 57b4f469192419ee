//! The values of the enumerated flags (clap `ValueEnum`s), mapped to the libraries' types.
//! Their variants carry no doc comments, so that `--help` lists them as
//! `[possible values: …]`, in the flags' order.

use biped_control::mpc::{MpcCost, PlanIndex};
use biped_control::schedule::library::GaitPlayer;
use biped_control::walking::{ImpactPolicy, PlanInterpolation};

/// `--impact` of `ilqr-walk` and `robustness`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Impact {
    Periodic,
    Hold,
    Replan,
}

impl From<Impact> for ImpactPolicy {
    fn from(i: Impact) -> Self {
        match i {
            Impact::Periodic => ImpactPolicy::Periodic,
            Impact::Hold => ImpactPolicy::Hold,
            Impact::Replan => ImpactPolicy::Replan,
        }
    }
}

/// `--impact` of `cycle --ilqr`: the gains of a fixed controller.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum FixedImpact {
    Periodic,
    Hold,
}

impl From<FixedImpact> for ImpactPolicy {
    fn from(i: FixedImpact) -> Self {
        match i {
            FixedImpact::Periodic => ImpactPolicy::Periodic,
            FixedImpact::Hold => ImpactPolicy::Hold,
        }
    }
}

/// `--interpolation` of the iLQR commands.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Interpolation {
    Phase,
    Linear,
    Zoh,
}

impl From<Interpolation> for PlanInterpolation {
    fn from(i: Interpolation) -> Self {
        match i {
            Interpolation::Phase => PlanInterpolation::Phase,
            Interpolation::Linear => PlanInterpolation::Linear,
            Interpolation::Zoh => PlanInterpolation::Zoh,
        }
    }
}

/// `--index` of `mpc-walk`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Index {
    Time,
    Phase,
}

impl From<Index> for PlanIndex {
    fn from(i: Index) -> Self {
        match i {
            Index::Time => PlanIndex::Time,
            Index::Phase => PlanIndex::Phase,
        }
    }
}

/// `--cost` of `mpc-walk`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Cost {
    Task,
    Track,
}

impl From<Cost> for MpcCost {
    fn from(c: Cost) -> Self {
        match c {
            Cost::Task => MpcCost::Task,
            Cost::Track => MpcCost::Track,
        }
    }
}

/// `--estimator` of the walking commands.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum Estimator {
    #[default]
    None,
    Ekf,
}

/// `--controller` of `schedule-walk` and `--then` of `transition`: what plays a gait.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Player {
    Ilqr,
    Mpc,
}

impl From<Player> for GaitPlayer {
    fn from(p: Player) -> Self {
        match p {
            Player::Ilqr => GaitPlayer::Ilqr,
            Player::Mpc => GaitPlayer::Mpc,
        }
    }
}

/// `--switch` of `schedule-walk`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Switch {
    Touchdown,
    Tick,
}

/// `--convention` of `ocp`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Convention {
    Spec,
    Half,
}

/// `--reference` of `ocp`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Reference {
    Intervals,
    Nodes,
}

impl From<Estimator> for biped_app::Estimator {
    fn from(e: Estimator) -> Self {
        match e {
            Estimator::None => biped_app::Estimator::None,
            Estimator::Ekf => biped_app::Estimator::Ekf,
        }
    }
}

impl Estimator {
    /// The flag's value (`none`, `ekf`).
    pub fn name(self) -> &'static str {
        match self {
            Estimator::None => "none",
            Estimator::Ekf => "ekf",
        }
    }
}

impl std::fmt::Display for Estimator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// `--estimator` of `robustness --controllers`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SuiteEstimator {
    None,
    Ekf,
    Both,
}

impl From<SuiteEstimator> for biped_app::robustness::SuiteEstimators {
    fn from(e: SuiteEstimator) -> Self {
        use biped_app::robustness::SuiteEstimators as S;
        match e {
            SuiteEstimator::None => S::None,
            SuiteEstimator::Ekf => S::Ekf,
            SuiteEstimator::Both => S::Both,
        }
    }
}
