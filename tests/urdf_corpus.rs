//! A malformed or impossible robot description is refused by name, never a panic: a corpus of
//! URDFs generated from the shipped Panda and UR5 (each spoiled in one place: a non-finite,
//! miscounted or unparsable number, a value out of its physical range or of a robot's size, a
//! duplicate name, an unknown link, a cycle, a mimic or a prismatic or floating joint on the
//! path), each loaded as a world loads it (a copy of the arm's world pointing at it), gives an
//! error naming the file and the link or joint, and no panic. And random URDF trees, valid and
//! invalid (proptest), go through the loader and, where it accepts them, the plant builder
//! without a panic (`PROPTEST_CASES` sets how many; `.ci/run` runs more).

use ddarm::{Experiment, Knobs};
use proptest::prelude::*;
use std::path::{Path, PathBuf};

fn repo(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// A shipped arm: its world, its URDF, the moving joints and their links, base and tip.
struct Arm {
    world: &'static str,
    urdf: &'static str,
    joints: &'static [&'static str],
    links: &'static [&'static str],
    base: &'static str,
    tip: &'static str,
}

const ARMS: [Arm; 2] = [
    Arm {
        world: "worlds/panda-surface.toml",
        urdf: "arms/panda/panda.urdf",
        joints: &[
            "panda_joint1",
            "panda_joint2",
            "panda_joint3",
            "panda_joint4",
            "panda_joint5",
            "panda_joint6",
            "panda_joint7",
        ],
        links: &[
            "panda_link1",
            "panda_link2",
            "panda_link3",
            "panda_link4",
            "panda_link5",
            "panda_link6",
            "panda_link7",
        ],
        base: "panda_link0",
        tip: "panda_hand_tcp",
    },
    Arm {
        world: "worlds/ur5-trajectory.toml",
        urdf: "arms/ur5/ur5_robot.urdf",
        joints: &[
            "shoulder_pan_joint",
            "shoulder_lift_joint",
            "elbow_joint",
            "wrist_1_joint",
            "wrist_2_joint",
            "wrist_3_joint",
        ],
        links: &[
            "shoulder_link",
            "upper_arm_link",
            "forearm_link",
            "wrist_1_link",
            "wrist_2_link",
            "wrist_3_link",
        ],
        base: "base_link",
        tip: "tool0",
    },
];

/// The element that opens with `<kind name="NAME"` (the first at the robot's level) as a byte
/// range of `text`.
fn block(text: &str, kind: &str, name: &str) -> Option<(usize, usize)> {
    let head = format!("<{kind} name=\"{name}\"");
    let mut from = 0;
    loop {
        let start = from + text[from..].find(&head)?;
        let rest = &text[start..];
        // A robot-level joint has a type; a <transmission>'s <joint name> does not.
        let line_end = rest.find('>')?;
        if kind == "joint" && !rest[..line_end].contains("type=") {
            from = start + head.len();
            continue;
        }
        let end = start + rest.find(&format!("</{kind}>"))?;
        return Some((start, end));
    }
}

/// `text` with attribute `attr` of the first `<tag ` after `anchor` inside that element set to
/// `value` (`tag` empty: the element's own opening tag).
fn set(
    text: &str,
    (kind, name): (&str, &str),
    anchor: &str,
    tag: &str,
    attr: &str,
    value: &str,
) -> String {
    let (start, end) = block(text, kind, name).expect("element");
    let b = &text[start..end];
    let from = b.find(anchor).expect("anchor");
    let t = if tag.is_empty() {
        0
    } else {
        from + b[from..].find(&format!("<{tag} ")).expect("tag")
    };
    let key = format!(" {attr}=\"");
    let a = t + b[t..].find(&key).expect("attribute") + key.len();
    let z = a + b[a..].find('"').expect("quote");
    format!("{}{}{}", &text[..start + a], value, &text[start + z..])
}

/// `text` with `extra` put just before the end of that element.
fn insert(text: &str, (kind, name): (&str, &str), extra: &str) -> String {
    let (_, end) = block(text, kind, name).expect("element");
    format!("{}{extra}{}", &text[..end], &text[end..])
}

/// One spoiled file and the name its refusal must give.
struct Bad {
    what: String,
    text: String,
    names: String,
}

fn corpus(arm: &Arm, text: &str) -> Vec<Bad> {
    let mut out = Vec::new();
    let mut add = |what: String, text: String, names: &str| {
        out.push(Bad {
            what,
            text,
            names: names.to_string(),
        })
    };
    for (k, &j) in arm.joints.iter().enumerate() {
        let el = ("joint", j);
        let other = arm.joints[(k + 1) % arm.joints.len()];
        for (what, tag, attr, value) in [
            ("a NaN in the origin", "origin", "xyz", "0 nan 0"),
            ("two numbers for rpy", "origin", "rpy", "0 0"),
            ("an origin 1e300 m away", "origin", "xyz", "1e300 0 0"),
            ("an infinite rpy", "origin", "rpy", "0 inf 0"),
            ("a word for a number", "axis", "xyz", "0 0 one"),
            ("a zero-length axis", "axis", "xyz", "0 0 0"),
            ("a negative effort", "limit", "effort", "-5"),
            ("a NaN effort", "limit", "effort", "NaN"),
            ("a negative velocity", "limit", "velocity", "-1"),
            ("a negative damping", "dynamics", "damping", "-1"),
            ("a NaN friction", "dynamics", "friction", "nan"),
            ("a negative friction", "dynamics", "friction", "-0.5"),
            ("a huge damping", "dynamics", "damping", "1e30"),
        ] {
            add(
                format!("{j}: {what}"),
                set(text, el, "", tag, attr, value),
                j,
            );
        }
        let crossed = set(text, el, "", "limit", "lower", "3");
        add(
            format!("{j}: lower above upper"),
            set(&crossed, el, "", "limit", "upper", "-3"),
            j,
        );
        add(
            format!("{j}: a mimic on the path"),
            insert(text, el, &format!("<mimic joint=\"{other}\"/>")),
            j,
        );
        for kind in ["prismatic", "floating", "planar"] {
            add(
                format!("{j}: a {kind} joint on the path"),
                set(text, el, "", "", "type", kind),
                j,
            );
        }
        add(
            format!("{j}: an unknown parent"),
            set(text, el, "", "parent", "link", "no_such_link"),
            j,
        );
        add(
            format!("{j}: an unknown child"),
            set(text, el, "", "child", "link", "no_such_link"),
            j,
        );
        if k > 0 {
            let prev = arm.joints[k - 1];
            add(
                format!("{j}: a duplicate joint name"),
                set(text, el, "", "", "name", prev),
                prev,
            );
        }
    }
    for (k, &l) in arm.links.iter().enumerate() {
        let el = ("link", l);
        for (what, tag, attr, value) in [
            ("a negative mass", "mass", "value", "-1"),
            ("a 1e300 kg mass", "mass", "value", "1e300"),
            ("a NaN mass", "mass", "value", "NaN"),
            (
                "an inertia breaking the triangle inequality",
                "inertia",
                "ixx",
                "100",
            ),
            ("a negative principal moment", "inertia", "iyy", "-0.5"),
            ("two numbers for ixx", "inertia", "ixx", "0.1 0.2"),
            ("a NaN in the inertial's origin", "origin", "xyz", "nan 0 0"),
            (
                "an inertial origin 1e300 m away",
                "origin",
                "xyz",
                "0 0 1e300",
            ),
        ] {
            add(
                format!("{l}: {what}"),
                set(text, el, "<inertial>", tag, attr, value),
                l,
            );
        }
        let other = if k > 0 { arm.links[k - 1] } else { arm.base };
        add(
            format!("{l}: a duplicate link name"),
            set(text, el, "", "", "name", other),
            other,
        );
    }
    let cycle = format!(
        "<joint name=\"back\" type=\"fixed\"><parent link=\"{}\"/><child link=\"{}\"/></joint></robot>",
        arm.tip, arm.base
    );
    add(
        "a joint from the tip back to the base".into(),
        text.replace("</robot>", &cycle),
        arm.base,
    );
    add(
        "an unclosed element".into(),
        text.replace("</robot>", "<link name=\"loose\">"),
        "",
    );
    out
}

#[test]
fn every_spoiled_urdf_is_refused_naming_the_element() {
    let dir = std::env::temp_dir().join(format!("ddarm-urdf-corpus-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let (mut total, mut panics) = (0, 0);
    let mut classes = std::collections::BTreeMap::<String, usize>::new();
    for arm in &ARMS {
        let text = std::fs::read_to_string(repo(arm.urdf)).expect("urdf");
        let world = std::fs::read_to_string(repo(arm.world)).expect("world");
        let line = world
            .lines()
            .find(|l| l.starts_with("urdf = "))
            .expect("urdf line")
            .to_string();
        for (i, bad) in corpus(arm, &text).into_iter().enumerate() {
            assert_ne!(bad.text, text, "{}: the mutation changed nothing", bad.what);
            let urdf = dir.join(format!("bad-{total}.urdf"));
            std::fs::write(&urdf, &bad.text).expect("write urdf");
            let w = dir.join(format!("bad-{total}.toml"));
            std::fs::write(
                &w,
                world.replace(&line, &format!("urdf = {:?}", urdf.display().to_string())),
            )
            .expect("write world");
            total += 1;
            let class = bad.what.split(": ").last().unwrap_or("").to_string();
            *classes.entry(class).or_default() += 1;
            let w_str = w.display().to_string();
            let result = std::panic::catch_unwind(|| {
                Experiment::open(&w_str, &[], &Knobs::default()).map(|_| ())
            });
            let Ok(result) = result else {
                panics += 1;
                println!("PANIC {} ({i}): {}", arm.urdf, bad.what);
                continue;
            };
            let msg = format!("{:#}", result.expect_err(&bad.what));
            let file = urdf.display().to_string();
            assert!(
                msg.contains(&file) && msg.contains(&bad.names),
                "{}: {} — the message must name the file and `{}`:\n{msg}",
                arm.urdf,
                bad.what,
                bad.names
            );
            if i < 3 || i % 40 == 0 {
                println!("{}: {}\n  {msg}", arm.urdf, bad.what);
            }
        }
    }
    println!("{total} spoiled URDFs, {panics} panics; per class: {classes:?}");
    assert_eq!(panics, 0);
    assert!(total >= 100, "{total} files");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A number a file could hold: sound, zero, negative, huge, NaN, infinite or not a number.
fn wild() -> BoxedStrategy<String> {
    prop_oneof![
        4 => (-2.0f64..2.0).prop_map(|v| format!("{v}")),
        1 => Just("0".to_string()),
        1 => Just("-1".to_string()),
        1 => Just("1e300".to_string()),
        1 => Just("nan".to_string()),
        1 => Just("inf".to_string()),
        1 => Just("x".to_string()),
    ]
    .boxed()
}

/// A sound number: the trees of a valid file.
fn sound() -> BoxedStrategy<String> {
    (-1.0f64..1.0).prop_map(|v| format!("{v}")).boxed()
}

fn triple(n: fn() -> BoxedStrategy<String>) -> BoxedStrategy<String> {
    prop_oneof![
        12 => (n(), n(), n()).prop_map(|(a, b, c)| format!("{a} {b} {c}")),
        1 => (n(), n()).prop_map(|(a, b)| format!("{a} {b}")),
    ]
    .boxed()
}

/// One joint of a random tree: its type, its parent (any link: a tree, a second parent or a
/// cycle), its origin, axis, limit and dynamics.
#[derive(Debug, Clone)]
struct RandomJoint {
    kind: &'static str,
    parent: usize,
    origin: (String, String),
    axis: String,
    limit: (String, String, String),
    dynamics: (String, String),
}

fn joint(n: fn() -> BoxedStrategy<String>) -> impl Strategy<Value = RandomJoint> {
    (
        prop_oneof![
            6 => Just("revolute"),
            2 => Just("continuous"),
            2 => Just("fixed"),
            1 => Just("prismatic"),
            1 => Just("floating"),
        ],
        0usize..8,
        (triple(n), triple(n)),
        prop_oneof![3 => Just("0 0 1".to_string()), 1 => triple(n)],
        (n(), n(), n()),
        (n(), n()),
    )
        .prop_map(
            |(kind, parent, origin, axis, limit, dynamics)| RandomJoint {
                kind,
                parent,
                origin,
                axis,
                limit,
                dynamics,
            },
        )
}

/// One link: its mass, its inertial's origin and tensor.
fn link(n: fn() -> BoxedStrategy<String>) -> impl Strategy<Value = (String, String, [String; 6])> {
    (
        prop_oneof![3 => (0.1f64..5.0).prop_map(|v| format!("{v}")), 1 => n()],
        triple(n),
        prop_oneof![
            3 => Just(["0.1", "0", "0", "0.1", "0", "0.1"].map(String::from)),
            1 => [n(), n(), n(), n(), n(), n()],
        ],
    )
}

type Tree = (Vec<RandomJoint>, Vec<(String, String, [String; 6])>);

/// Three sound numbers.
fn three() -> BoxedStrategy<String> {
    (sound(), sound(), sound())
        .prop_map(|(a, b, c)| format!("{a} {b} {c}"))
        .boxed()
}

/// A valid tree: n links each hung from one before it by a revolute, continuous or fixed joint,
/// every number physical (the origins and axes still random).
fn valid_tree() -> impl Strategy<Value = Tree> {
    (1usize..6).prop_flat_map(|n| {
        let joints = prop::collection::vec(
            (
                prop_oneof![3 => Just("revolute"), 1 => Just("continuous"), 1 => Just("fixed")],
                0usize..8,
                (three(), three()),
                three(),
            ),
            n,
        );
        let links = prop::collection::vec((0.1f64..5.0, three()), n);
        (joints, links).prop_map(|(js, ls)| {
            let joints = js
                .into_iter()
                .enumerate()
                .map(|(i, (kind, p, origin, axis))| RandomJoint {
                    kind,
                    // Any link before this joint's child: a tree.
                    parent: p % (i + 1),
                    origin,
                    axis,
                    limit: ("-1".into(), "1".into(), "10".into()),
                    dynamics: ("0.1".into(), "0.01".into()),
                })
                .collect();
            let links = ls
                .into_iter()
                .map(|(m, xyz)| {
                    (
                        m.to_string(),
                        xyz,
                        ["0.1", "0", "0", "0.1", "0", "0.1"].map(String::from),
                    )
                })
                .collect();
            (joints, links)
        })
    })
}

/// A third of the trees valid, a third with sound numbers on a random structure, a third with
/// wild numbers.
fn tree() -> impl Strategy<Value = Tree> {
    prop_oneof![
        valid_tree(),
        (
            prop::collection::vec(joint(sound), 1..6),
            prop::collection::vec(link(sound), 1..6)
        ),
        (
            prop::collection::vec(joint(wild), 1..6),
            prop::collection::vec(link(wild), 1..6)
        ),
    ]
}

fn robot((joints, links): &Tree) -> String {
    let mut s = String::from("<robot name=\"r\"><link name=\"l0\"/>");
    for (i, (mass, xyz, t)) in links.iter().enumerate() {
        s += &format!(
            "<link name=\"l{}\"><inertial><origin xyz=\"{xyz}\" rpy=\"0 0 0\"/><mass value=\"{mass}\"/><inertia ixx=\"{}\" ixy=\"{}\" ixz=\"{}\" iyy=\"{}\" iyz=\"{}\" izz=\"{}\"/></inertial></link>",
            i + 1, t[0], t[1], t[2], t[3], t[4], t[5]
        );
    }
    for (i, j) in joints.iter().enumerate() {
        let parent = j.parent % (links.len() + 1);
        s += &format!(
            "<joint name=\"j{}\" type=\"{}\"><origin xyz=\"{}\" rpy=\"{}\"/><parent link=\"l{parent}\"/><child link=\"l{}\"/><axis xyz=\"{}\"/><limit lower=\"{}\" upper=\"{}\" effort=\"{}\" velocity=\"1\"/><dynamics damping=\"{}\" friction=\"{}\"/></joint>",
            i + 1, j.kind, j.origin.0, j.origin.1, (i + 1).min(links.len()), j.axis, j.limit.0, j.limit.1, j.limit.2, j.dynamics.0, j.dynamics.1
        );
    }
    s + "</robot>"
}

/// The loader and the plant builder take any tree without a panic: an error, or a chain whose
/// every number is finite and a Rapier plant built from it and stepped 10 ms. `PROPTEST_CASES`
/// trees (256 by default).
#[test]
fn random_trees_never_panic() {
    use proptest::test_runner::{Config, TestRunner};
    let cases = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(256);
    let mut runner = TestRunner::new(Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    });
    let counts = std::cell::Cell::new([0usize; 3]);
    runner
        .run(&tree(), |t| {
            let text = robot(&t);
            let tip = format!("l{}", t.1.len());
            let mut c = counts.get();
            let chain = ddarm::input::urdf::robot_of("random.urdf", &text)
                .and_then(|r| ddarm::input::urdf::chain_of("random.urdf", &r, "l0", &tip, 9.81));
            match chain {
                Err(e) => {
                    prop_assert!(e.to_string().starts_with("random.urdf: "), "{e}");
                    c[0] += 1;
                }
                Ok(chain) => {
                    c[1] += 1;
                    for j in &chain.joints {
                        prop_assert!(
                            j.mass_kg.is_finite() && j.origin_m.iter().all(|v| v.is_finite())
                        );
                    }
                    // The plant builder: the chain's Rapier multibody, stepped 10 ms.
                    let zeros = vec![0.0; chain.dof()];
                    if ddarm::sim::multibody::passive_release(
                        &chain, &zeros, &zeros, 1e-3, 0.01, 10,
                    )
                    .is_ok()
                    {
                        c[2] += 1;
                    }
                }
            }
            counts.set(c);
            Ok(())
        })
        .expect("no random tree panics or breaks a chain");
    let [refused, chains, plants] = counts.get();
    println!(
        "{cases} random URDF trees: {refused} refused by name, {chains} chains, {plants} plants built and stepped, 0 panics"
    );
    assert!(chains > 0, "some trees must be valid");
}
