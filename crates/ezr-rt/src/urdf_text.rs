//! URDF text before it reaches the parser: the elements the model does not use are removed,
//! so that what a robot's maker put there for other tools cannot stop a load.
//!
//! The model needs links (names, inertials), joints (type, origin, axis, limits) and the
//! tree; it never reads geometry, so these elements go, with everything inside them:
//! `<visual>`, `<collision>` (meshes with `package://` URIs, materials and their textures;
//! urdf-rs refuses an empty `<texture/>`), `<gazebo>`, `<transmission>`, `<sensor>`, and the
//! robot-level `<material>` definitions. XML comments go too (they may quote elements).
//! What is left is parsed by urdf-rs as before, and everything the model needs is still
//! checked by name ([`crate::robot::LoadError`]).

/// The elements removed, with all they contain.
pub const UNUSED_ELEMENTS: [&str; 6] = [
    "visual",
    "collision",
    "gazebo",
    "transmission",
    "sensor",
    "material",
];

/// `text` without XML comments and without the [`UNUSED_ELEMENTS`]. Text that is not
/// well-formed where an element would end (an opening tag without its end) is left as it
/// is from there on, for the parser to refuse with its own message.
pub fn strip_unused(text: &str) -> String {
    strip_elements(text, &UNUSED_ELEMENTS)
}

/// `text` without XML comments and without the elements named in `names` (with all they
/// contain); see [`strip_unused`].
pub fn strip_elements(text: &str, names: &[&str]) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(at) = rest.find('<') {
        out.push_str(&rest[..at]);
        let tail = &rest[at..];
        if let Some(body) = tail.strip_prefix("<!--") {
            match body.find("-->") {
                Some(end) => {
                    rest = &body[end + 3..];
                    continue;
                }
                None => {
                    out.push_str(tail);
                    return out;
                }
            }
        }
        match names.iter().find(|n| opens(tail, n)) {
            Some(name) => match element_end(tail, name) {
                Some(end) => rest = &tail[end..],
                None => {
                    out.push_str(tail);
                    return out;
                }
            },
            None => {
                out.push('<');
                rest = &tail[1..];
            }
        }
    }
    out.push_str(rest);
    out
}

/// Whether `s` starts with an opening tag of element `name` (`<name>`, `<name ...`,
/// `<name/>`; not `<names>`).
fn opens(s: &str, name: &str) -> bool {
    s.strip_prefix('<')
        .and_then(|s| s.strip_prefix(name))
        .and_then(|s| s.chars().next())
        .is_some_and(|c| c == '>' || c == '/' || c.is_whitespace())
}

/// The length of the element `name` that `s` starts with, nested elements of the same name
/// included; `None` when it does not end.
fn element_end(s: &str, name: &str) -> Option<usize> {
    let close = format!("</{name}");
    let mut depth = 0usize;
    let mut i = 0;
    while i < s.len() {
        let t = &s[i..];
        if opens(t, name) {
            let gt = t.find('>')?;
            if t[..gt].ends_with('/') {
                if depth == 0 {
                    return Some(i + gt + 1);
                }
            } else {
                depth += 1;
            }
            i += gt + 1;
        } else if t.starts_with(&close) {
            let gt = t.find('>')?;
            depth = depth.checked_sub(1)?;
            i += gt + 1;
            if depth == 0 {
                return Some(i);
            }
        } else {
            i += t.chars().next().map_or(1, char::len_utf8);
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unused_elements_go_with_their_contents_and_the_rest_stays() {
        let urdf = r#"<robot name="r"><!-- <link name="commented"/> -->
<material name="grey"><color rgba="0.5 0.5 0.5 1"/><texture/></material>
<link name="a"><inertial><mass value="1"/></inertial>
  <visual><geometry><mesh filename="package://r/a.dae"/></geometry>
    <material name="m"><texture/></material></visual>
  <collision name="c"><geometry><box size="1 1 1"/></geometry></collision>
  <visualization_note/></link>
<gazebo reference="a"><sensor name="imu" type="imu"><gazebo/></sensor></gazebo>
<transmission name="t"><joint name="j"/></transmission>
<sensor name="s"/></robot>"#;
        let s = strip_unused(urdf);
        for gone in [
            "commented",
            "grey",
            "texture",
            "package://",
            "<collision",
            "<gazebo",
            "imu",
            "transmission",
            "<sensor",
            "<visual>",
        ] {
            assert!(!s.contains(gone), "{gone} left in {s}");
        }
        for kept in [
            "<link name=\"a\">",
            "<mass value=\"1\"/>",
            "<visualization_note/>",
            "</robot>",
        ] {
            assert!(s.contains(kept), "{kept} lost from {s}");
        }
    }

    #[test]
    fn an_element_that_does_not_end_is_left_for_the_parser() {
        let s = strip_unused("<robot><visual><geometry/></robot>");
        assert_eq!(s, "<robot><visual><geometry/></robot>");
    }
}
