//! # learner — the offline gait learner of RE gait
//!
//! Owns (DESIGN.md §1–§5): the robot model ([`model`]) and its TOML description
//! ([`robot_file`]), URDF export ([`urdf`]), kinematics and dynamics ([`dynamics`]), the gait parameterisation ([`gait`]), the
//! nominal gait planner ([`planner`]), the evaluator of objective (1) and its constraints
//! ([`evaluator`]), gait-table export ([`table`]) and the `learner` command line ([`cli`]).
//! [`problem`] is the contract with the solvers; [`eda_s_q`] and [`solver`] hold EDA_S_Q and
//! the solver trait with its executor, [`baselines`] the algorithms it is compared with,
//! [`learn`] the main job, [`walk`] the report of a whole walk (start, strides, stop,
//! standing) on the shared timeline, [`compare`], [`stats`], [`plot`] and [`results`] the
//! Table I experiment and the paper's figures, [`sim`] the MuJoCo simulation before the robot
//! (its rollout behind the cargo feature `sim`).
#![forbid(unsafe_code)]
#![deny(missing_docs)]
#![deny(clippy::float_cmp)]

pub mod baselines;
pub mod cli;
pub mod compare;
pub mod dynamics;
pub mod eda_s_q;
pub mod evaluator;
pub mod gait;
pub mod genome;
pub mod learn;
pub mod model;
pub mod output;
pub mod planner;
pub mod plot;
pub mod problem;
pub mod report;
pub mod results;
pub mod robot_file;
pub mod segments;
pub mod setup;
pub mod sim;
pub mod solver;
pub mod stats;
pub mod synthetic;
pub mod table;
pub mod urdf;
pub mod walk;
