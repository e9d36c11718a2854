//! The link tree of a URDF file and the choice of its default chain (the rules are
//! in [`super::urdf`]'s module docs).

use std::collections::HashMap;

/// The link tree, by index into `robot.links` / `robot.joints`.
pub(super) struct Tree {
    link_index: HashMap<String, usize>,
    joint_index: HashMap<String, usize>,
    /// `parent_joint[link]`: the joint whose child is `link`.
    parent_joint: Vec<Option<usize>>,
    /// `child_joints[link]`: joints whose parent is `link`, in file order.
    child_joints: Vec<Vec<usize>>,
    /// `joint_parent[joint]`, `joint_child[joint]`: link indices.
    joint_parent: Vec<usize>,
    joint_child: Vec<usize>,
}

/// The chain's two ends, and why the chain ends at its tip when a hand rule chose it.
pub(super) struct Ends {
    pub(super) base: usize,
    pub(super) tip: usize,
    /// E.g. `chain ends at panda_hand: 2 finger branches (panda_finger_joint2 mimics
    /// panda_finger_joint1)`; `None` when the tip was given or no hand rule applied.
    pub(super) note: Option<String>,
}

/// A movable joint with a `<mimic>` follows its master: it moves links but is not a
/// free joint of the chain.
fn is_free(j: &urdf_rs::Joint) -> bool {
    j.joint_type != urdf_rs::JointType::Fixed && j.mimic.is_none()
}

fn is_movable(j: &urdf_rs::Joint) -> bool {
    j.joint_type != urdf_rs::JointType::Fixed
}

impl Tree {
    pub(super) fn new(robot: &urdf_rs::Robot) -> Result<Tree, String> {
        if robot.links.is_empty() {
            return Err("the robot has no links".into());
        }
        let mut link_index = HashMap::new();
        for (i, l) in robot.links.iter().enumerate() {
            if link_index.insert(l.name.clone(), i).is_some() {
                return Err(format!("link `{}` is defined twice", l.name));
            }
        }
        let mut joint_index = HashMap::new();
        let n = robot.links.len();
        let mut parent_joint = vec![None; n];
        let mut child_joints = vec![Vec::new(); n];
        let mut joint_parent = Vec::with_capacity(robot.joints.len());
        let mut joint_child = Vec::with_capacity(robot.joints.len());
        for (ji, j) in robot.joints.iter().enumerate() {
            if joint_index.insert(j.name.clone(), ji).is_some() {
                return Err(format!("joint `{}` is defined twice", j.name));
            }
            let find = |role: &str, link: &str| {
                link_index
                    .get(link)
                    .copied()
                    .ok_or_else(|| format!("joint `{}`: {role} link `{link}` is not defined", j.name))
            };
            let parent = find("parent", &j.parent.link)?;
            let child = find("child", &j.child.link)?;
            if parent == child {
                return Err(format!("joint `{}`: link `{}` is its own parent", j.name, j.child.link));
            }
            if let Some(other) = parent_joint[child] {
                let other: &urdf_rs::Joint = &robot.joints[other];
                return Err(format!(
                    "link `{}` is the child of two joints, `{}` and `{}`: not a tree",
                    j.child.link, other.name, j.name
                ));
            }
            parent_joint[child] = Some(ji);
            child_joints[parent].push(ji);
            joint_parent.push(parent);
            joint_child.push(child);
        }
        Ok(Tree {
            link_index,
            joint_index,
            parent_joint,
            child_joints,
            joint_parent,
            joint_child,
        })
    }

    /// The joint named `name`, if the file defines it.
    fn joint(&self, name: &str) -> Option<usize> {
        self.joint_index.get(name).copied()
    }

    fn link(&self, robot: &urdf_rs::Robot, role: &str, name: &str) -> Result<usize, String> {
        self.link_index.get(name).copied().ok_or_else(|| {
            let mut names: Vec<&str> = robot.links.iter().map(|l| l.name.as_str()).collect();
            names.sort_unstable();
            format!(
                "{role} link `{name}` is not a link of the robot (links: {})",
                names.join(", ")
            )
        })
    }

    /// Walks from `link` towards the root; returns the root, or an error on a cycle.
    fn root_above(&self, robot: &urdf_rs::Robot, mut link: usize) -> Result<usize, String> {
        for _ in 0..=self.joint_parent.len() {
            match self.parent_joint[link] {
                Some(j) => link = self.joint_parent[j],
                None => return Ok(link),
            }
        }
        Err(format!(
            "the joints above link `{}` form a cycle",
            robot.links[link].name
        ))
    }

    /// The (base, tip) links, applying the defaults.
    pub(super) fn choose_ends(
        &self,
        robot: &urdf_rs::Robot,
        base_link: Option<&str>,
        tip_link: Option<&str>,
    ) -> Result<Ends, String> {
        let tip = tip_link.map(|t| self.link(robot, "tip", t)).transpose()?;
        let base = match (base_link, tip) {
            (Some(b), _) => self.link(robot, "base", b)?,
            (None, Some(t)) => self.root_above(robot, t)?,
            (None, None) => {
                let roots: Vec<usize> = (0..robot.links.len())
                    .filter(|&l| self.parent_joint[l].is_none())
                    .collect();
                match roots.as_slice() {
                    [] => return Err("no root link: the joints form a cycle".into()),
                    [r] => *r,
                    many => {
                        return Err(format!(
                            "robot `{}` has several root links: {}; pass a base link",
                            robot.name,
                            name_list(robot, many)
                        ));
                    }
                }
            }
        };
        let (tip, note) = match tip {
            Some(t) => (t, None),
            None => self.default_tip(robot, base)?,
        };
        if base == tip {
            return Err(format!(
                "base and tip are the same link `{}`: there is no chain",
                robot.links[base].name
            ));
        }
        Ok(Ends { base, tip, note })
    }

    /// The default tip below `base` and the hand note (rules 1 to 4 of the module docs).
    fn default_tip(&self, robot: &urdf_rs::Robot, base: usize) -> Result<(usize, Option<String>), String> {
        let leaves = self.leaves_below(robot, base);
        let Some(most) = leaves.iter().map(|l| l.free).max() else {
            return Err(format!(
                "link `{}` has no joints below it: there is no chain",
                robot.links[base].name
            ));
        };
        let best: Vec<&Leaf> = leaves.iter().filter(|l| l.free == most).collect();
        if let Some(hand) = self.mimic_hand(robot, base, &best) {
            return Ok(hand);
        }
        // One entry per free branch that reaches `most` free joints.
        let mut branches: Vec<Option<usize>> = Vec::new();
        for leaf in &best {
            if !branches.contains(&leaf.last_free) {
                branches.push(leaf.last_free);
            }
        }
        let fixed_tip = |last_free: Option<usize>| match last_free {
            Some(j) => self.fixed_tip(robot, self.joint_child[j]),
            None => self.fixed_tip(robot, base),
        };
        match branches.as_slice() {
            [one] => {
                let tip = fixed_tip(*one);
                if tip == base {
                    return Err(format!(
                        "there are no movable joints below link `{}`: there is no chain",
                        robot.links[base].name
                    ));
                }
                Ok((tip, None))
            }
            many => {
                if let Some(hand) = self.finger_hand(robot, base, &best) {
                    return Ok(hand);
                }
                let tips: Vec<usize> = many.iter().map(|&b| fixed_tip(b)).collect();
                Err(format!(
                    "robot `{}` is not a serial chain: {} branches have the most movable joints ({most}), ending at links {}; pass a tip link (--tip-link) to choose one",
                    robot.name,
                    tips.len(),
                    name_list(robot, &tips)
                ))
            }
        }
    }

    /// Links from `top` down to `link` (both included); empty when `link` is not below `top`.
    fn path_links(&self, top: usize, link: usize) -> Vec<usize> {
        let mut links = vec![link];
        let mut at = link;
        while at != top {
            match self.parent_joint[at] {
                Some(j) if links.len() <= self.joint_parent.len() => {
                    at = self.joint_parent[j];
                    links.push(at);
                }
                _ => return Vec::new(),
            }
        }
        links.reverse();
        links
    }

    /// Joints from `top` down to `link` whose kind passes `count`.
    fn count_joints(
        &self,
        robot: &urdf_rs::Robot,
        top: usize,
        link: usize,
        count: fn(&urdf_rs::Joint) -> bool,
    ) -> usize {
        self.path_links(top, link)
            .iter()
            .skip(1)
            .filter_map(|&l| self.parent_joint[l])
            .filter(|&j| count(&robot.joints[j]))
            .count()
    }

    /// Rule 3: the first link on the way from `base` to every best leaf where a mimic
    /// joint and its master hang on different branches (a gripper's coupled fingers),
    /// with at least one free joint above it.
    fn mimic_hand(&self, robot: &urdf_rs::Robot, base: usize, best: &[&Leaf]) -> Option<(usize, Option<String>)> {
        let splits = self.mimic_splits(robot, base);
        if splits.is_empty() {
            return None;
        }
        let first_hand = |leaf: &Leaf| {
            self.path_links(base, leaf.link)
                .into_iter()
                .skip(1)
                .find(|l| splits.contains_key(l))
        };
        let hand = first_hand(best.first()?)?;
        if best.iter().any(|l| first_hand(l) != Some(hand)) || self.count_joints(robot, base, hand, is_free) == 0 {
            return None;
        }
        let mut by_master: Vec<(usize, Vec<usize>)> = Vec::new();
        for &(mimic, master) in &splits[&hand] {
            match by_master.iter_mut().find(|(m, _)| *m == master) {
                Some((_, mimics)) => mimics.push(mimic),
                None => by_master.push((master, vec![mimic])),
            }
        }
        let couplings: Vec<String> = by_master
            .iter()
            .map(|(master, mimics)| {
                let names: Vec<&str> = mimics.iter().map(|&j| robot.joints[j].name.as_str()).collect();
                let verb = if names.len() == 1 { "mimics" } else { "mimic" };
                format!("{} {verb} {}", names.join(", "), robot.joints[*master].name)
            })
            .collect();
        Some((hand, Some(self.hand_note(robot, hand, &couplings.join("; ")))))
    }

    /// For every mimic joint below `base` whose master is on another branch: the link
    /// where the two branches split, with the (mimic, master) pairs split there.
    fn mimic_splits(&self, robot: &urdf_rs::Robot, base: usize) -> HashMap<usize, Vec<(usize, usize)>> {
        let mut splits: HashMap<usize, Vec<(usize, usize)>> = HashMap::new();
        for (ji, j) in robot.joints.iter().enumerate() {
            let Some(master) = j.mimic.as_ref().and_then(|m| self.joint(&m.joint)) else {
                continue;
            };
            let mimic_path = self.path_links(base, self.joint_child[ji]);
            let master_path = self.path_links(base, self.joint_child[master]);
            let common = mimic_path.iter().zip(&master_path).take_while(|(a, b)| a == b).count();
            // Neither joint is above the other: both paths go on below the split.
            if common > 0 && common < mimic_path.len() && common < master_path.len() {
                splits.entry(mimic_path[common - 1]).or_default().push((ji, master));
            }
        }
        splits
    }

    /// Rule 4: rival branches without mimic joints that split at one link into short
    /// branches (each with fewer movable joints than the free joints above the split)
    /// are a gripper's independent fingers.
    fn finger_hand(&self, robot: &urdf_rs::Robot, base: usize, best: &[&Leaf]) -> Option<(usize, Option<String>)> {
        let paths: Vec<Vec<usize>> = best.iter().map(|l| self.path_links(base, l.link)).collect();
        let first = paths.first()?;
        let common = (0..first.len())
            .take_while(|&i| paths.iter().all(|p| p.get(i) == Some(&first[i])))
            .count();
        let split = first[common.checked_sub(1)?];
        let above = self.count_joints(robot, base, split, is_free);
        let below = best
            .iter()
            .map(|l| self.count_joints(robot, split, l.link, is_movable))
            .max()?;
        if above == 0 || below >= above {
            return None;
        }
        let fingers: Vec<&str> = self.child_joints[split]
            .iter()
            .filter(|&&j| is_movable(&robot.joints[j]))
            .map(|&j| robot.joints[j].name.as_str())
            .collect();
        let text = format!("independent joints {}", fingers.join(", "));
        Some((split, Some(self.hand_note(robot, split, &text))))
    }

    /// `chain ends at HAND: N finger branches (DETAIL)`, N the branches below `hand`
    /// that hold a movable joint.
    fn hand_note(&self, robot: &urdf_rs::Robot, hand: usize, detail: &str) -> String {
        let fingers = self.child_joints[hand]
            .iter()
            .filter(|&&j| self.moves_below(robot, j))
            .count();
        format!(
            "chain ends at {}: {fingers} finger branches ({detail})",
            robot.links[hand].name
        )
    }

    /// Whether joint `j` or a joint below it is movable.
    fn moves_below(&self, robot: &urdf_rs::Robot, j: usize) -> bool {
        let mut stack = vec![j];
        let mut seen = 0;
        while let Some(j) = stack.pop() {
            seen += 1;
            if is_movable(&robot.joints[j]) {
                return true;
            }
            if seen <= self.joint_parent.len() {
                stack.extend(&self.child_joints[self.joint_child[j]]);
            }
        }
        false
    }

    /// Leaf links in the subtree below `base` (excluding `base` itself), in file
    /// order, each with the free joints on its path from `base`.
    fn leaves_below(&self, robot: &urdf_rs::Robot, base: usize) -> Vec<Leaf> {
        let mut leaves = Vec::new();
        let mut visited = vec![false; self.parent_joint.len()];
        let mut stack = vec![(base, 0, None)];
        visited[base] = true;
        while let Some((link, free, last_free)) = stack.pop() {
            if self.child_joints[link].is_empty() && link != base {
                leaves.push(Leaf { link, free, last_free });
            }
            for &j in self.child_joints[link].iter().rev() {
                let child = self.joint_child[j];
                if !visited[child] {
                    visited[child] = true;
                    let below = if is_free(&robot.joints[j]) {
                        (child, free + 1, Some(j))
                    } else {
                        (child, free, last_free)
                    };
                    stack.push(below);
                }
            }
        }
        leaves.sort_unstable_by_key(|l| l.link);
        leaves
    }

    /// The tip reached from `start` below the last free joint (rule 2 of the module
    /// docs): the unique `…tool0` link below, else down while the tree does not branch.
    fn fixed_tip(&self, robot: &urdf_rs::Robot, start: usize) -> usize {
        let mut below = Vec::new();
        let mut stack = vec![start];
        // Bounded: the subtree has at most every link once (a cycle is reported elsewhere).
        while let Some(link) = stack.pop() {
            if below.len() > self.parent_joint.len() {
                break;
            }
            below.push(link);
            stack.extend(self.child_joints[link].iter().map(|&j| self.joint_child[j]));
        }
        let tool0: Vec<usize> = below
            .iter()
            .copied()
            .filter(|&l| robot.links[l].name.ends_with(TOOL_FRAME))
            .collect();
        if let [t] = tool0.as_slice() {
            return *t;
        }
        let mut link = start;
        for _ in 0..self.parent_joint.len() {
            match self.child_joints[link].as_slice() {
                [only] => link = self.joint_child[*only],
                _ => break,
            }
        }
        link
    }

    /// Joint indices from `base` down to `tip`.
    pub(super) fn chain(&self, robot: &urdf_rs::Robot, base: usize, tip: usize) -> Result<Vec<usize>, String> {
        let mut joints = Vec::new();
        let mut link = tip;
        while link != base {
            match self.parent_joint[link] {
                Some(j) if joints.len() <= self.joint_parent.len() => {
                    joints.push(j);
                    link = self.joint_parent[j];
                }
                Some(_) => {
                    return Err(format!(
                        "the joints above link `{}` form a cycle",
                        robot.links[tip].name
                    ));
                }
                None => {
                    return Err(format!(
                        "tip link `{}` is not below base link `{}`",
                        robot.links[tip].name, robot.links[base].name
                    ));
                }
            }
        }
        joints.reverse();
        Ok(joints)
    }
}

/// The name (or name suffix, for prefixed files) of the ROS-Industrial tool frame,
/// the default tip where fixed frames branch after the last movable joint.
const TOOL_FRAME: &str = "tool0";

/// A leaf link with the free joints on its path from the base.
struct Leaf {
    link: usize,
    /// Number of free (movable, not mimic) joints on the path.
    free: usize,
    /// The last free joint on the path, if any.
    last_free: Option<usize>,
}

fn name_list(robot: &urdf_rs::Robot, links: &[usize]) -> String {
    links
        .iter()
        .map(|&l| robot.links[l].name.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}
