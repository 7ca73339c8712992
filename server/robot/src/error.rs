//! Errors of this crate's fallible entry points (URDF loading). Each says what and where:
//! the URDF element (joint or link name), the field, and what was expected.

use thiserror::Error;

#[derive(Debug, Error, Clone, PartialEq)]
pub enum ModelError {
    #[error("URDF parse error: {0}")]
    Parse(String),
    #[error("URDF has no root link (every link is some joint's child)")]
    NoRoot,
    #[error("URDF has several root links: {0:?}; expected one tree")]
    SeveralRoots(Vec<String>),
    #[error("joint `{joint}` names unknown link `{link}`")]
    UnknownLink { joint: String, link: String },
    #[error("link `{link}` is the child of several joints")]
    SeveralParents { link: String },
    #[error("duplicate {kind} name `{name}`")]
    Duplicate { kind: &'static str, name: String },
    #[error(
        "joint `{joint}` has type {kind}; only revolute, continuous, fixed and prismatic (gripper, locked) are supported"
    )]
    UnsupportedJoint { joint: String, kind: String },
    #[error(
        "revolute joint `{joint}` branches off link `{parent}`; the actuated joints must form one serial chain"
    )]
    Branch { joint: String, parent: String },
    #[error("found {found} actuated joints, expected {expected}")]
    JointCount { found: usize, expected: usize },
    #[error("{element}: {field} = {value} is invalid, expected {expected}")]
    InvalidValue {
        element: String,
        field: &'static str,
        value: f64,
        expected: &'static str,
    },
    #[error("frame `{frame}` not found among the URDF links (or it was excluded)")]
    MissingFrame { frame: String },
    #[error("frame `{frame}` is not rigidly attached to the last actuated link")]
    FrameNotOnLastBody { frame: String },
}
