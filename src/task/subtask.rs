//! The subtasks an environment can pose, each a config with its four parts (initial state,
//! reward, success, failure) in its own module; this enum only routes to them.
//!
//! How a subtask starts has two parts. [`StartRules`] say how its training starts are drawn
//! beyond the env config's initial-state distribution (which end of the target, where targets
//! rest, what it holds); [`SubtaskConfig::setup`] is what it sets on a state pointed at its
//! target before its first step (its goal's field, the doors its grid counts, the fridge
//! skills' gripper exemption), the one set-up that `RearrangeEnv::reset` and the chaining
//! runner both apply.

use std::collections::BTreeMap;

use nalgebra::Vector3;
use serde::Deserialize;

use super::action::GripperMask;
use super::articulated::{self, Articulated, ArticulatedConfig, ArticulatedParams};
use super::monolithic::{self, Delivery, MonolithicConfig};
use super::navigate::{self, NavigateConfig, Towards};
use super::pick::{self, PickConfig};
use super::place::{self, PlaceConfig};
use super::reach::{self, ReachConfig};
use super::state::{Distances, EnvState, StepEvents};
use crate::episode::Target;
use crate::scene::{Apartment, Container, DistanceField};

#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum SubtaskConfig {
    Pick(PickConfig),
    Place(PlaceConfig),
    OpenDrawer(ArticulatedConfig),
    CloseDrawer(ArticulatedConfig),
    OpenFridge(ArticulatedConfig),
    CloseFridge(ArticulatedConfig),
    Navigate(NavigateConfig),
    /// The monolithic baseline: one target fetched the whole way (see `monolithic.rs`).
    Monolithic(MonolithicConfig),
    /// Not a paper skill: Pick's approach alone (see `reach.rs`).
    Reach(ReachConfig),
}

/// Which end of a target a skill works at.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum End {
    /// s0, where the object starts.
    Start,
    /// s*, its goal.
    Goal,
}

impl End {
    /// Where `target` rests at this end, and on which receptacle.
    pub fn of(self, target: &Target) -> (Vector3<f64>, &str) {
        match self {
            End::Start => (Vector3::from(target.start), &target.start_receptacle),
            End::Goal => (Vector3::from(target.goal), &target.goal_receptacle),
        }
    }
}

/// Where a skill's targets rest (at the end it works: s0, or s* for Place): in a container, or
/// on an open receptacle. Configs write `"drawer"`, `"fridge"` or `"open"`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(from = "TargetInName")]
pub enum TargetIn {
    In(Container),
    /// An open receptacle (table, counter, sofa…).
    Open,
}

/// How a config names a [`TargetIn`].
#[derive(Deserialize)]
#[serde(rename_all = "snake_case")]
enum TargetInName {
    Drawer,
    Fridge,
    Open,
}

impl From<TargetInName> for TargetIn {
    fn from(name: TargetInName) -> TargetIn {
        match name {
            TargetInName::Drawer => TargetIn::In(Container::Drawer),
            TargetInName::Fridge => TargetIn::In(Container::Fridge),
            TargetInName::Open => TargetIn::Open,
        }
    }
}

impl TargetIn {
    pub fn of(apartment: &Apartment, receptacle: &str) -> TargetIn {
        apartment.container_of(receptacle).map_or(TargetIn::Open, |c| TargetIn::In(c.shape.kind))
    }

    pub fn describe(self) -> &'static str {
        match self {
            TargetIn::In(Container::Drawer) => "in a drawer",
            TargetIn::In(Container::Fridge) => "in the fridge",
            TargetIn::Open => "on an open receptacle",
        }
    }
}

/// How a subtask's training starts are drawn, beyond the env config's initial-state
/// distribution: the "initial state" sentences of its appendix paragraph.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StartRules {
    /// Which end of the target the skill works at: s0 (Pick, Open, Close, the monolithic
    /// baseline), s* (Place), or either, drawn per start (navigation, as its config says).
    pub towards: Towards,
    /// Where its targets rest, where the env config does not say: the Open/Close skills' own
    /// container; any, for the others.
    pub target_in: Option<TargetIn>,
    /// The door it moves stays out of the navigation grid: the base follows it as it swings.
    pub moves_container: bool,
    /// Starts with the target in the gripper when working at its s*: Place always; navigation
    /// as its config says (in a chain it carries the target there).
    pub holds_at_goal: bool,
    /// The end-effector's start is perturbed (every skill but navigation, whose arm stays at
    /// rest).
    pub perturbs_end_effector: bool,
}

/// What a subtask sets on a state pointed at its target before its first step.
#[derive(Debug, Clone)]
pub struct Setup {
    /// Navigation's geodesic field to the goal's region (the navigation skill and the
    /// monolithic baseline; `None` for the others, or where no navigable cell qualifies).
    pub goal_field: Option<DistanceField>,
    /// The monolithic baseline's s*, which its goal moves to once the target is held.
    pub delivery: Option<Delivery>,
    /// The fridge skills' gripper works at the door: its contacts with the fridge are no
    /// collisions.
    pub exempt_gripper: bool,
    /// Whether the subtask pays a navigation reward, and so needs the fields.
    navigates: bool,
}

impl Setup {
    /// Whether the subtask can start: every goal it navigates to has navigable cells.
    pub fn reachable(&self) -> bool {
        !self.navigates || (self.goal_field.is_some() && self.delivery.as_ref().is_none_or(|d| d.field.is_some()))
    }

    /// Sets the goal field and the exemption on `state`; returns the delivery, for the caller
    /// that moves the goal on once the target is held.
    pub fn apply(self, state: &mut EnvState) -> Option<Delivery> {
        state.goal_field = self.goal_field;
        if self.exempt_gripper {
            state.exempt_gripper_contacts();
        }
        self.delivery
    }
}

/// What the true state says of a subtask after a step, in its own failure type: each subtask
/// module's `evaluate` computes it once, and its `reward` and the judgement read it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Verdict<F> {
    pub success: bool,
    pub failure: Option<F>,
}

/// What one step earned and whether it ended the subtask.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Judgement {
    pub reward: f64,
    pub success: bool,
    pub failure: Option<Failure>,
}

impl Judgement {
    pub fn of<F: Into<Failure>>(reward: f64, verdict: Verdict<F>) -> Judgement {
        Judgement { reward, success: verdict.success, failure: verdict.failure.map(Into::into) }
    }
}

/// Why an episode failed: the subtask's own words, and the kind the training logs count.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Failure {
    pub reason: &'static str,
    pub kind: FailureKind,
}

/// The kinds of failure, shared by every subtask.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FailureKind {
    /// The collision force passed the skill's limit.
    Force,
    /// A wrong object or handle grasped.
    WrongObject,
    /// The held object or handle slipped, or was let go where it should not have been.
    Dropped,
    /// The base left the region an Open/Close skill must stay in.
    RegionLeft,
    /// Navigation's stop called away from the goal.
    StoppedAway,
    /// Anything else: an articulation moved back or too fast, the physics diverged.
    Other,
}

impl FailureKind {
    pub const ALL: [FailureKind; 6] =
        [FailureKind::Force, FailureKind::WrongObject, FailureKind::Dropped, FailureKind::RegionLeft, FailureKind::StoppedAway, FailureKind::Other];

    /// The kind's name in the training logs' columns.
    pub fn name(self) -> &'static str {
        match self {
            FailureKind::Force => "force",
            FailureKind::WrongObject => "wrong_object",
            FailureKind::Dropped => "dropped",
            FailureKind::RegionLeft => "region_left",
            FailureKind::StoppedAway => "stopped_away",
            FailureKind::Other => "other",
        }
    }
}

impl SubtaskConfig {
    pub fn name(&self) -> &'static str {
        match self {
            SubtaskConfig::Pick(_) => "pick",
            SubtaskConfig::Place(_) => "place",
            SubtaskConfig::Navigate(_) => "navigate",
            SubtaskConfig::Monolithic(_) => "monolithic",
            SubtaskConfig::Reach(_) => "reach",
            other => other.articulated().map_or("?", |(skill, _)| skill.name()),
        }
    }

    /// The Open/Close skill and its overrides, if this is one.
    pub fn articulated(&self) -> Option<(Articulated, &ArticulatedConfig)> {
        match self {
            SubtaskConfig::OpenDrawer(c) => Some((Articulated::OpenDrawer, c)),
            SubtaskConfig::CloseDrawer(c) => Some((Articulated::CloseDrawer, c)),
            SubtaskConfig::OpenFridge(c) => Some((Articulated::OpenFridge, c)),
            SubtaskConfig::CloseFridge(c) => Some((Articulated::CloseFridge, c)),
            _ => None,
        }
    }

    /// The navigation skill's config, if this is the navigation skill (it acts with the
    /// discrete actions).
    pub fn navigation(&self) -> Option<&NavigateConfig> {
        match self {
            SubtaskConfig::Navigate(c) => Some(c),
            _ => None,
        }
    }

    /// The navigation reward's config wherever the subtask pays one: the navigation skill's
    /// and the monolithic baseline's (the state then needs the goal's geodesic field).
    pub fn navigation_reward(&self) -> Option<&NavigateConfig> {
        match self {
            SubtaskConfig::Navigate(c) => Some(c),
            SubtaskConfig::Monolithic(c) => Some(&c.navigate),
            _ => None,
        }
    }

    /// How its training starts are drawn (see [`StartRules`]).
    pub fn start_rules(&self) -> StartRules {
        let articulated = self.articulated().map(|(skill, _)| skill);
        StartRules {
            towards: match self {
                SubtaskConfig::Place(_) => Towards::To(End::Goal),
                SubtaskConfig::Navigate(c) => c.towards,
                _ => Towards::To(End::Start),
            },
            target_in: articulated.map(|skill| TargetIn::In(skill.container())),
            moves_container: articulated.is_some(),
            holds_at_goal: match self {
                SubtaskConfig::Place(_) => true,
                SubtaskConfig::Navigate(c) => c.hold_towards_goal,
                _ => false,
            },
            perturbs_end_effector: self.navigation().is_none(),
        }
    }

    /// Whether a drawn start is no start: navigation's, already at its goal.
    pub fn starts_done(&self, d: &Distances) -> bool {
        self.navigation().is_some_and(|nav| navigate::at_goal(nav, d))
    }

    /// The door joints the navigation grid is built with: `joints`, less the door of the
    /// container `container_joint` where the subtask moves it.
    pub fn grid_doors(&self, mut joints: BTreeMap<String, f64>, container_joint: Option<&str>) -> BTreeMap<String, f64> {
        if let (true, Some(joint)) = (self.start_rules().moves_container, container_joint) {
            joints.remove(joint);
        }
        joints
    }

    /// What the subtask sets on a state pointed at `target`, working at `goal` on `receptacle`
    /// of `apartment` (its doors already as the grid should count them).
    pub fn setup(&self, apartment: &Apartment, target: &Target, goal: Vector3<f64>, receptacle: &str) -> Setup {
        let navigation = self.navigation_reward();
        Setup {
            goal_field: navigation.and_then(|nav| navigate::goal_field(nav, apartment, receptacle, goal)),
            delivery: match self {
                SubtaskConfig::Monolithic(mono) => Some(Delivery::of(&mono.navigate, apartment, target)),
                _ => None,
            },
            exempt_gripper: self.articulated().is_some_and(|(skill, _)| skill.is_fridge()),
            navigates: navigation.is_some(),
        }
    }

    /// The gripper mask of the skill: Pick cannot release, Place cannot grasp again.
    pub fn gripper_mask(&self) -> GripperMask {
        match self {
            SubtaskConfig::Pick(_) => GripperMask::NoRelease,
            SubtaskConfig::Place(_) => GripperMask::NoRegrasp,
            _ => GripperMask::Free,
        }
    }

    /// The step from `before` to `s`: its reward, and whether it ended the subtask.
    pub fn judge(&self, before: &Distances, s: &EnvState, events: &StepEvents) -> Judgement {
        match self {
            SubtaskConfig::Pick(c) => {
                let verdict = pick::evaluate(c, before, s, events);
                Judgement::of(pick::reward(c, before, s, events, &verdict), verdict)
            }
            SubtaskConfig::Place(c) => {
                let verdict = place::evaluate(c, before, s, events);
                Judgement::of(place::reward(c, before, s, events, &verdict), verdict)
            }
            SubtaskConfig::Navigate(c) => {
                let verdict = navigate::evaluate(c, before, s, events);
                Judgement::of(navigate::reward(c, before, s, events, &verdict), verdict)
            }
            SubtaskConfig::Reach(c) => {
                let verdict = reach::evaluate(c, before, s, events);
                Judgement::of(reach::reward(c, before, s, events, &verdict), verdict)
            }
            SubtaskConfig::Monolithic(c) => monolithic::judge(c, before, s, events),
            other => {
                let (skill, config) = other.articulated().expect("the other subtasks are Open/Close");
                let p = ArticulatedParams::of(skill, config);
                let verdict = articulated::evaluate(&p, before, s, events);
                Judgement::of(articulated::reward(&p, before, s, events, &verdict), verdict)
            }
        }
    }
}
