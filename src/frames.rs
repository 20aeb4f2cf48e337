//! A tree of coordinate frames (no ROS): the latest transform of each
//! frame in its parent, as TF broadcasts them, and the pose of one frame
//! in another by composing the chains up to their common root.
//!
//! Like tf2, a frame has one parent (a new parent replaces the old one),
//! names are compared without a leading `/`, and static and dynamic
//! transforms live in one tree. Unlike tf2 there is no history: a lookup
//! composes the latest transform of every link (guidance re-solves on the
//! current poses; it never asks for the past).

use nalgebra::Isometry3;
use std::collections::HashMap;
use thiserror::Error;

/// Why a frame's pose cannot be found.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum FrameError {
    /// No transform names this frame, as child or as parent. Fix: publish
    /// it on `/tf` or `/tf_static`, or map the object to a frame that is.
    #[error("frame '{0}' has not been received on /tf or /tf_static")]
    Unknown(String),
    /// Both frames are known but their chains end in different roots.
    /// Fix: publish the transform that joins the two trees.
    #[error("frame '{from}' does not connect to '{to}' (their trees' roots are '{from_root}' and '{to_root}')")]
    NotConnected {
        /// The frame looked up.
        from: String,
        /// The frame it was looked up in.
        to: String,
        /// Root of `from`'s tree.
        from_root: String,
        /// Root of `to`'s tree.
        to_root: String,
    },
    /// Following parents comes back to a frame already visited. Fix: the
    /// broadcasters disagree about who is whose parent.
    #[error("the chain from frame '{0}' loops (a frame is its own ancestor)")]
    Loop(String),
    /// A transform that cannot enter the tree: empty names, a frame its
    /// own parent, or non-finite numbers.
    #[error("transform '{parent}' -> '{child}' refused: {why}")]
    Refused {
        /// Parent frame as given.
        parent: String,
        /// Child frame as given.
        child: String,
        /// What is wrong.
        why: &'static str,
    },
}

/// One link: a frame's pose in its parent.
#[derive(Debug, Clone, PartialEq)]
struct Link {
    parent: String,
    /// Pose of the child in the parent (`p_parent = pose · p_child`).
    pose: Isometry3<f64>,
    /// From `/tf_static`.
    is_static: bool,
}

/// The frames received so far.
#[derive(Debug, Clone, Default)]
pub struct FrameTree {
    /// Child frame → its link to its parent.
    links: HashMap<String, Link>,
}

/// A frame name as tf2 compares it: without a leading `/`.
fn canonical(name: &str) -> &str {
    name.strip_prefix('/').unwrap_or(name)
}

impl FrameTree {
    /// Empty.
    pub fn new() -> Self {
        Self::default()
    }

    /// Sets `child`'s pose in `parent` (replacing any earlier link of
    /// `child`): whether anything changed.
    pub fn set(
        &mut self,
        parent: &str,
        child: &str,
        pose: &Isometry3<f64>,
        is_static: bool,
    ) -> Result<bool, FrameError> {
        let (p, c) = (canonical(parent), canonical(child));
        let refuse = |why| FrameError::Refused {
            parent: parent.to_string(),
            child: child.to_string(),
            why,
        };
        if p.is_empty() || c.is_empty() {
            return Err(refuse("empty frame name"));
        }
        if p == c {
            return Err(refuse("a frame cannot be its own parent"));
        }
        let finite = pose.translation.vector.iter().all(|x| x.is_finite())
            && pose.rotation.coords.iter().all(|x| x.is_finite());
        if !finite {
            return Err(refuse("non-finite translation or rotation"));
        }
        let link = Link {
            parent: p.to_string(),
            pose: *pose,
            is_static,
        };
        let changed = self.links.get(c) != Some(&link);
        if changed {
            self.links.insert(c.to_string(), link);
        }
        Ok(changed)
    }

    /// Whether any transform names `frame`, as child or as parent.
    pub fn knows(&self, frame: &str) -> bool {
        let f = canonical(frame);
        self.links.contains_key(f) || self.links.values().any(|l| l.parent == f)
    }

    /// How many frames have a parent (links received).
    pub fn len(&self) -> usize {
        self.links.len()
    }

    /// No link received yet.
    pub fn is_empty(&self) -> bool {
        self.links.is_empty()
    }

    /// `frame`'s pose in the root of its tree, and that root.
    fn in_root<'a>(&'a self, frame: &'a str) -> Result<(Isometry3<f64>, &'a str), FrameError> {
        let mut pose = Isometry3::identity();
        let mut at = frame;
        // A chain longer than the number of links has visited a frame twice.
        for _ in 0..=self.links.len() {
            match self.links.get(at) {
                Some(l) => {
                    pose = l.pose * pose;
                    at = &l.parent;
                }
                None => return Ok((pose, at)),
            }
        }
        Err(FrameError::Loop(frame.to_string()))
    }

    /// The pose of frame `source` in frame `target` (`p_target = pose ·
    /// p_source`), composing the latest links. The same name is the
    /// identity, known or not.
    pub fn lookup(&self, target: &str, source: &str) -> Result<Isometry3<f64>, FrameError> {
        let (t, s) = (canonical(target), canonical(source));
        if t == s {
            return Ok(Isometry3::identity());
        }
        for f in [s, t] {
            if !self.knows(f) {
                return Err(FrameError::Unknown(f.to_string()));
            }
        }
        let (root_s, rs) = self.in_root(s)?;
        let (root_t, rt) = self.in_root(t)?;
        if rs != rt {
            return Err(FrameError::NotConnected {
                from: s.to_string(),
                to: t.to_string(),
                from_root: rs.to_string(),
                to_root: rt.to_string(),
            });
        }
        Ok(root_t.inverse() * root_s)
    }

    /// How many links came from `/tf_static`.
    pub fn static_links(&self) -> usize {
        self.links.values().filter(|l| l.is_static).count()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::{Translation3, UnitQuaternion, Vector3};

    fn pose(t: [f64; 3], axis: [f64; 3], angle: f64) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::new(t[0], t[1], t[2]),
            UnitQuaternion::from_scaled_axis(Vector3::from(axis).normalize() * angle),
        )
    }

    /// world → base → link1 → tool and world → camera → marker: every pose
    /// lookup equals the product of the links, whichever two frames.
    #[test]
    fn lookups_compose_the_links_between_any_two_frames() {
        let mut tree = FrameTree::new();
        let base = pose([1.0, 0.0, 0.5], [0.0, 0.0, 1.0], 0.3);
        let link1 = pose([0.0, 0.2, 0.4], [1.0, 1.0, 0.0], 1.1);
        let tool = pose([0.1, 0.0, 0.0], [0.0, 1.0, 0.0], -0.7);
        let camera = pose([-0.5, 2.0, 1.5], [1.0, 0.0, 0.0], 2.9);
        let marker = pose([0.0, 0.0, 0.8], [0.3, -0.2, 1.0], 0.4);
        tree.set("world", "base", &base, true).unwrap();
        tree.set("base", "link1", &link1, false).unwrap();
        tree.set("/link1", "tool", &tool, false).unwrap();
        tree.set("world", "camera", &camera, true).unwrap();
        tree.set("camera", "marker", &marker, false).unwrap();
        let world_tool = base * link1 * tool;
        let world_marker = camera * marker;
        assert_relative_eq!(
            tree.lookup("world", "tool").unwrap(),
            world_tool,
            epsilon = 1e-12
        );
        assert_relative_eq!(
            tree.lookup("/world", "/tool").unwrap(),
            world_tool,
            epsilon = 1e-12
        );
        let tool_marker = world_tool.inverse() * world_marker;
        assert_relative_eq!(
            tree.lookup("tool", "marker").unwrap(),
            tool_marker,
            epsilon = 1e-12
        );
        assert_relative_eq!(
            tree.lookup("marker", "tool").unwrap(),
            tool_marker.inverse(),
            epsilon = 1e-12
        );
        assert_eq!(
            tree.lookup("nowhere", "nowhere").unwrap(),
            Isometry3::identity()
        );
        assert_eq!(tree.static_links(), 2);
        // A point of the tool, mapped both ways, agrees.
        let p = nalgebra::Point3::new(0.3, -0.1, 0.2);
        let q = tree.lookup("world", "tool").unwrap() * p;
        assert_relative_eq!(base * (link1 * (tool * p)), q, epsilon = 1e-12);
    }

    #[test]
    fn a_new_parent_replaces_the_old_link() {
        let mut tree = FrameTree::new();
        let a = pose([1.0, 2.0, 3.0], [0.0, 0.0, 1.0], 0.5);
        tree.set("world", "part", &a, false).unwrap();
        assert!(!tree.set("world", "part", &a, false).unwrap());
        tree.set("world", "fixture", &a, false).unwrap();
        let b = pose([0.0, 0.1, 0.0], [1.0, 0.0, 0.0], 0.2);
        assert!(tree.set("fixture", "part", &b, false).unwrap());
        assert_relative_eq!(
            tree.lookup("world", "part").unwrap(),
            a * b,
            epsilon = 1e-12
        );
        assert_eq!(tree.len(), 2);
    }

    #[test]
    fn unknown_frames_disconnected_trees_and_loops_are_named() {
        let mut tree = FrameTree::new();
        let a = pose([1.0, 0.0, 0.0], [0.0, 0.0, 1.0], 0.0);
        tree.set("world", "table", &a, false).unwrap();
        tree.set("odom", "robot", &a, false).unwrap();
        assert_eq!(
            tree.lookup("world", "cup"),
            Err(FrameError::Unknown("cup".into()))
        );
        let e = tree.lookup("world", "robot").unwrap_err();
        assert_eq!(
            e,
            FrameError::NotConnected {
                from: "robot".into(),
                to: "world".into(),
                from_root: "odom".into(),
                to_root: "world".into(),
            }
        );
        assert!(e.to_string().contains("'odom'"), "{e}");
        tree.set("robot", "odom", &a, false).unwrap();
        assert!(matches!(
            tree.lookup("world", "robot"),
            Err(FrameError::Loop(_))
        ));
    }

    #[test]
    fn bad_transforms_are_refused_and_change_nothing() {
        let mut tree = FrameTree::new();
        let a = pose([1.0, 0.0, 0.0], [0.0, 0.0, 1.0], 0.0);
        assert!(tree.set("", "x", &a, false).is_err());
        assert!(tree.set("x", "/x", &a, false).is_err());
        let mut nan = a;
        nan.translation.vector.x = f64::NAN;
        let e = tree.set("world", "x", &nan, false).unwrap_err();
        assert!(e.to_string().contains("non-finite"), "{e}");
        assert!(tree.is_empty());
    }
}
