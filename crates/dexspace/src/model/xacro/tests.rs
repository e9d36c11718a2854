//! Unit tests of the expander, one or more per construct. Every expected output
//! is written by hand from xacro's documented behaviour and Python's semantics
//! (e.g. Python prints `7/2` as `3.5`, `-7//2` as `-4`, `1e-5` as `1e-05`).

use super::*;
use std::fs;

const NS: &str = "xmlns:xacro=\"http://www.ros.org/wiki/xacro\"";

/// A document around `inner`.
pub(super) fn doc(inner: &str) -> String {
    format!("<robot name=\"r\" {NS}>\n{inner}\n</robot>\n")
}

/// The output without its XML declaration and banner lines.
fn body(urdf: &str) -> String {
    let mut lines: Vec<&str> = urdf.lines().skip(2).collect();
    lines.push("");
    lines.join("\n")
}

/// Writes `files` (name, text) into a new folder, expands the first.
pub(super) fn expand_files(files: &[(&str, &str)], opts: &XacroOptions) -> Result<String, XacroError> {
    let dir = tempfile::tempdir().unwrap();
    for (name, text) in files {
        let path = dir.path().join(name);
        fs::create_dir_all(path.parent().unwrap()).unwrap();
        fs::write(path, text).unwrap();
    }
    expand_file(&dir.path().join(files[0].0), opts).map(|e| body(&e.urdf))
}

fn expand(inner: &str) -> String {
    expand_files(&[("main.urdf.xacro", &doc(inner))], &XacroOptions::default()).unwrap_or_else(|e| panic!("{e}"))
}

/// The text of `<v x="EXPR"/>` after expansion.
fn value(expr: &str) -> String {
    let out = expand(&format!("<v x=\"{expr}\"/>"));
    let start = out.find("x=\"").unwrap() + 3;
    let end = out[start..].find('"').unwrap() + start;
    out[start..end].to_string()
}

#[test]
fn properties_substitute_in_attributes_and_text() {
    let out = expand(
        "  <xacro:property name=\"len\" value=\"0.5\"/>\n  <xacro:property name=\"name\" value=\"arm\"/>\n  \
         <link name=\"${name}_link\" length=\"${len}\" literal=\"$${len} $$(arg x)\"/>\n  <t>${len*2} m</t>",
    );
    assert_eq!(
        out,
        "<robot name=\"r\">\n  <link length=\"0.5\" literal=\"${len} $(arg x)\" name=\"arm_link\"/>\n  <t>1.0 m</t>\n</robot>\n"
    );
}

#[test]
fn properties_are_lazy_and_literals_typed() {
    // `a` uses `b` defined after it: evaluated at first use, as xacro does.
    let out = expand(
        "<xacro:property name=\"a\" value=\"${b*2}\"/><xacro:property name=\"b\" value=\"3\"/>\
         <xacro:property name=\"s\" value=\"'quoted text'\"/><xacro:property name=\"t\" value=\"true\"/>\
         <v a=\"${a}\" s=\"${s}\" t=\"${t}\" sum=\"${b + 0.5}\"/>",
    );
    assert!(
        out.contains("<v a=\"6\" s=\"quoted text\" sum=\"3.5\" t=\"True\"/>"),
        "{out}"
    );
}

#[test]
fn property_default_remove_and_eager() {
    let out = expand(
        "<xacro:property name=\"a\" value=\"1\"/><xacro:property name=\"a\" default=\"2\"/>\
         <xacro:property name=\"b\" default=\"3\"/>\
         <xacro:property name=\"c\" value=\"${a}\" lazy_eval=\"false\"/><xacro:property name=\"a\" value=\"9\"/>\
         <v a=\"${a}\" b=\"${b}\" c=\"${c}\"/>",
    );
    assert!(out.contains("<v a=\"9\" b=\"3\" c=\"1\"/>"), "{out}");
    let removed = expand_files(
        &[(
            "m.xacro",
            &doc("<xacro:property name=\"a\" value=\"1\"/><xacro:property name=\"a\" remove=\"true\"/><v a=\"${a}\"/>"),
        )],
        &XacroOptions::default(),
    );
    assert!(removed.unwrap_err().to_string().contains("unknown property `a`"));
}

#[test]
fn block_properties_insert_their_children() {
    let out = expand(
        "<xacro:property name=\"org\"><origin xyz=\"1 2 3\"/><axis xyz=\"0 0 1\"/></xacro:property>\
         <joint name=\"j\"><xacro:insert_block name=\"org\"/></joint>",
    );
    assert!(
        out.contains("<joint name=\"j\">\n    <origin xyz=\"1 2 3\"/>\n    <axis xyz=\"0 0 1\"/>\n  </joint>"),
        "{out}"
    );
}

#[test]
fn arithmetic_as_python() {
    let cases = [
        ("${1+2*3}", "7"),
        ("${(1+2)*3}", "9"),
        ("${2**10}", "1024"),
        ("${2**-1}", "0.5"),
        ("${-2**2}", "-4"),
        ("${7/2}", "3.5"),
        ("${4/2}", "2.0"),
        ("${7//2}", "3"),
        ("${-7//2}", "-4"),
        ("${-7%3}", "2"),
        ("${7.5%2}", "1.5"),
        ("${- -3}", "3"),
        ("${0.1+0.2}", "0.30000000000000004"),
        ("${1e-5}", "1e-05"),
        ("${1e16}", "1e+16"),
        ("${3*0.5}", "1.5"),
        ("${True + 1}", "2"),
    ];
    for (expr, want) in cases {
        assert_eq!(value(expr), want, "{expr}");
    }
}

#[test]
fn comparisons_logic_and_strings() {
    let cases = [
        ("${1 &lt; 2 &lt; 3}", "True"),
        ("${1 &lt; 2 &gt; 3}", "False"),
        ("${1 == 1.0}", "True"),
        ("${3 != 4}", "True"),
        ("${not 0}", "True"),
        ("${0 or 'x'}", "x"),
        ("${1 and 2}", "2"),
        ("${'' and 1}", ""),
        ("${True and not False}", "True"),
        ("${'a' + 'b'}", "ab"),
        ("${'ab' * 2}", "abab"),
        ("${'a' in 'cat'}", "True"),
        ("${'x' if 2 &gt; 1 else 'y'}", "x"),
        ("${'x' if 2 &lt; 1 else 'y'}", "y"),
        ("${[1, 2, 3][1]}", "2"),
        ("${[1, 2][-1]}", "2"),
        ("${len('abc')}", "3"),
        ("${str(1.0) + 'm'}", "1.0m"),
        ("${None is None}", "True"),
    ];
    for (expr, want) in cases {
        assert_eq!(value(expr), want, "{expr}");
    }
}

#[test]
fn math_functions_and_constants() {
    let cases = [
        ("${pi}", "3.141592653589793"),
        ("${pi/2}", "1.5707963267948966"),
        ("${math.pi/2}", "1.5707963267948966"),
        ("${radians(180)}", "3.141592653589793"),
        ("${degrees(pi/2)}", "90.0"),
        ("${sin(0)}", "0.0"),
        ("${cos(0)}", "1.0"),
        ("${tan(0)}", "0.0"),
        ("${asin(1)}", "1.5707963267948966"),
        ("${acos(1)}", "0.0"),
        ("${atan(0)}", "0.0"),
        ("${atan2(1, 1)*4}", "3.141592653589793"),
        ("${math.atan2(0, -1)}", "3.141592653589793"),
        ("${sqrt(16)}", "4.0"),
        ("${abs(-3)}", "3"),
        ("${abs(-2.5)}", "2.5"),
        ("${floor(2.7)}", "2"),
        ("${ceil(2.1)}", "3"),
        ("${floor(-2.5)}", "-3"),
        ("${min(3, 1, 2)}", "1"),
        ("${max([1, 5])}", "5"),
        ("${pow(2, 3)}", "8.0"),
        ("${log(1)}", "0.0"),
        ("${log(8, 2)}", "3.0"),
        ("${exp(0)}", "1.0"),
        ("${float('1.5')}", "1.5"),
        ("${float(2)}", "2.0"),
        ("${int(2.9)}", "2"),
        ("${int('7')}", "7"),
        ("${round(2.5)}", "2"),
        ("${round(3.5)}", "4"),
        ("${round(2.675, 1)}", "2.7"),
    ];
    for (expr, want) in cases {
        assert_eq!(value(expr), want, "{expr}");
    }
}

#[test]
fn macros_with_parameters_and_defaults() {
    let out = expand(
        "<xacro:macro name=\"link\" params=\"name len:=1 xyz:='0 0 0'\">\
           <link name=\"${name}\" len=\"${len}\" xyz=\"${xyz}\"/>\
         </xacro:macro>\
         <xacro:link name=\"a\"/><xacro:link name=\"b\" len=\"2.5\" xyz=\"1 0 0\"/>",
    );
    assert!(out.contains("<link len=\"1\" name=\"a\" xyz=\"0 0 0\"/>"), "{out}");
    assert!(out.contains("<link len=\"2.5\" name=\"b\" xyz=\"1 0 0\"/>"), "{out}");
}

#[test]
fn forwarded_defaults_take_the_callers_property() {
    let out = expand(
        "<xacro:property name=\"prefix\" value=\"left_\"/>\
         <xacro:macro name=\"m\" params=\"prefix:=^ side:=^|right\"><v p=\"${prefix}\" s=\"${side}\"/></xacro:macro>\
         <xacro:m/>",
    );
    assert!(out.contains("<v p=\"left_\" s=\"right\"/>"), "{out}");
}

#[test]
fn block_parameters_and_insert_block() {
    let out = expand(
        "<xacro:macro name=\"joint\" params=\"name *origin **rest\">\
           <joint name=\"${name}\"><xacro:insert_block name=\"origin\"/><xacro:insert_block name=\"rest\"/></joint>\
         </xacro:macro>\
         <xacro:joint name=\"j1\"><origin xyz=\"0 0 ${0.1*3}\"/><rest><axis xyz=\"0 0 1\"/><limit lower=\"-1\"/></rest></xacro:joint>",
    );
    assert!(
        out.contains(
            "<joint name=\"j1\">\n    <origin xyz=\"0 0 0.30000000000000004\"/>\n    <axis xyz=\"0 0 1\"/>\n    <limit lower=\"-1\"/>\n  </joint>"
        ),
        "{out}"
    );
}

#[test]
fn macros_scope_dynamically_and_keep_their_properties_local() {
    // The body sees the caller's properties (xacro's dynamic scoping); a property set
    // in the body stays in it unless scope="parent"; nested calls work.
    let out = expand(
        "<xacro:macro name=\"inner\" params=\"\"><v outer=\"${outer_value}\"/></xacro:macro>\
         <xacro:macro name=\"outer\" params=\"outer_value\">\
           <xacro:property name=\"local\" value=\"1\"/><xacro:property name=\"up\" value=\"2\" scope=\"parent\"/><xacro:inner/>\
         </xacro:macro>\
         <xacro:outer outer_value=\"7\"/><w up=\"${up}\" local=\"${'local' in 'x'}\"/>",
    );
    assert!(out.contains("<v outer=\"7\"/>"), "{out}");
    assert!(out.contains("<w local=\"False\" up=\"2\"/>"), "{out}");
    let hidden = expand_files(
        &[(
            "m.xacro",
            &doc(
                "<xacro:macro name=\"m\" params=\"\"><xacro:property name=\"p\" value=\"1\"/></xacro:macro><xacro:m/><v p=\"${p}\"/>",
            ),
        )],
        &XacroOptions::default(),
    );
    assert!(hidden.unwrap_err().to_string().contains("unknown property `p`"));
}

#[test]
fn recursive_macros_build_chains() {
    let out = expand(
        "<xacro:macro name=\"chain\" params=\"n\"><link name=\"l${n}\"/>\
           <xacro:if value=\"${n &gt; 1}\"><xacro:chain n=\"${n-1}\"/></xacro:if></xacro:macro><xacro:chain n=\"3\"/>",
    );
    assert!(
        out.contains("<link name=\"l3\"/>\n  <link name=\"l2\"/>\n  <link name=\"l1\"/>"),
        "{out}"
    );
}

#[test]
fn dynamic_calls_elements_and_attributes() {
    let out = expand(
        "<xacro:macro name=\"m\" params=\"a\"><v a=\"${a}\"/></xacro:macro>\
         <xacro:property name=\"which\" value=\"m\"/><xacro:call macro=\"${which}\" a=\"1\"/>\
         <xacro:property name=\"tag\" value=\"link\"/>\
         <xacro:element xacro:name=\"${tag}\" name=\"l\"><xacro:attribute name=\"type\" value=\"${1+1}\"/></xacro:element>",
    );
    assert!(out.contains("<v a=\"1\"/>"), "{out}");
    assert!(out.contains("<link name=\"l\" type=\"2\"/>"), "{out}");
}

#[test]
fn conditions_accept_xacros_booleans() {
    let out = expand(
        "<xacro:property name=\"on\" value=\"true\"/>\
         <xacro:if value=\"true\"><a/></xacro:if><xacro:if value=\"1\"><b/></xacro:if><xacro:if value=\"0\"><c/></xacro:if>\
         <xacro:if value=\"${on}\"><d/></xacro:if><xacro:unless value=\"${on}\"><e/></xacro:unless>\
         <xacro:unless value=\"false\"><f/></xacro:unless><xacro:if value=\"${2 &gt; 3}\"><g/></xacro:if>\
         <xacro:if value=\"False\"><h/></xacro:if><xacro:if value=\"1.0\"><i/></xacro:if>",
    );
    assert_eq!(
        out,
        "<robot name=\"r\">\n  <a/>\n  <b/>\n  <d/>\n  <f/>\n  <i/>\n</robot>\n"
    );
}

#[test]
fn args_default_and_caller_override() {
    let text = doc(
        "<xacro:arg name=\"prefix\" default=\"left_\"/><xacro:arg name=\"n\" default=\"2\"/>\
         <v p=\"$(arg prefix)base\" twice=\"${$(arg n) * 2}\" e=\"$(eval 1 + n)\" x=\"${xacro.arg('prefix')}\"/>",
    );
    let plain = expand_files(&[("m.xacro", &text)], &XacroOptions::default()).unwrap();
    assert!(
        plain.contains("<v e=\"3\" p=\"left_base\" twice=\"4\" x=\"left_\"/>"),
        "{plain}"
    );
    let mut opts = XacroOptions::default();
    opts.args.insert("prefix".into(), "right_".into());
    opts.args.insert("n".into(), "5".into());
    let given = expand_files(&[("m.xacro", &text)], &opts).unwrap();
    assert!(
        given.contains("<v e=\"6\" p=\"right_base\" twice=\"10\" x=\"right_\"/>"),
        "{given}"
    );
}

#[test]
fn includes_resolve_from_the_including_file() {
    let files = [
        (
            "robot/main.urdf.xacro",
            doc("<xacro:include filename=\"parts/arm.xacro\"/><xacro:arm/>"),
        ),
        (
            "robot/parts/arm.xacro",
            doc(
                "<xacro:include filename=\"../common/dims.xacro\"/><xacro:macro name=\"arm\" params=\"\"><link len=\"${length}\"/></xacro:macro>",
            ),
        ),
        (
            "robot/common/dims.xacro",
            doc("<xacro:property name=\"length\" value=\"0.25\"/>"),
        ),
    ];
    let files: Vec<(&str, &str)> = files.iter().map(|(n, t)| (*n, t.as_str())).collect();
    let out = expand_files(&files, &XacroOptions::default()).unwrap();
    assert_eq!(out, "<robot name=\"r\">\n  <link len=\"0.25\"/>\n</robot>\n");
    let optional = expand("<xacro:include filename=\"missing.xacro\" optional=\"true\"/><ok/>");
    assert!(optional.contains("<ok/>"), "{optional}");
}

#[test]
fn find_uses_given_folders_then_searches_above() {
    let dir = tempfile::tempdir().unwrap();
    let ws = dir.path();
    // A package named by its package.xml (folder name differs), one named by its folder.
    fs::create_dir_all(ws.join("src/arm_desc_folder/urdf")).unwrap();
    fs::write(
        ws.join("src/arm_desc_folder/package.xml"),
        "<?xml version=\"1.0\"?><package format=\"2\"><name>arm_description</name></package>",
    )
    .unwrap();
    fs::write(ws.join("src/arm_desc_folder/urdf/a.xacro"), doc("<from_xml/>")).unwrap();
    fs::create_dir_all(ws.join("src/tools/urdf")).unwrap();
    fs::write(ws.join("src/tools/urdf/t.xacro"), doc("<from_folder/>")).unwrap();
    fs::write(
        ws.join("src/arm_desc_folder/urdf/main.urdf.xacro"),
        doc("<xacro:include filename=\"$(find arm_description)/urdf/a.xacro\"/>\
             <xacro:include filename=\"package://tools/urdf/t.xacro\"/><d v=\"$(dirname)\"/>"),
    )
    .unwrap();
    let main = ws.join("src/arm_desc_folder/urdf/main.urdf.xacro");
    let out = expand_file(&main, &XacroOptions::default()).unwrap().urdf;
    let urdf_dir = fs::canonicalize(ws.join("src/arm_desc_folder/urdf")).unwrap();
    assert!(out.contains("<from_xml/>") && out.contains("<from_folder/>"), "{out}");
    assert!(out.contains(&format!("<d v=\"{}\"/>", urdf_dir.display())), "{out}");
    // A given folder wins over the search.
    fs::create_dir_all(ws.join("other/urdf")).unwrap();
    fs::write(ws.join("other/urdf/a.xacro"), doc("<given/>")).unwrap();
    let mut opts = XacroOptions::default();
    opts.packages.insert("arm_description".into(), ws.join("other"));
    let out = expand_file(&main, &opts).unwrap().urdf;
    assert!(out.contains("<given/>") && !out.contains("<from_xml/>"), "{out}");
    // `$(find)` gives the resolved folder, so a relative one reads the same anywhere.
    let probe = ws.join("other/urdf/probe.xacro");
    fs::write(&probe, doc("<d v=\"$(find arm_description)\"/>")).unwrap();
    let out = expand_file(&probe, &opts).unwrap().urdf;
    let other = fs::canonicalize(ws.join("other")).unwrap();
    assert!(out.contains(&format!("<d v=\"{}\"/>", other.display())), "{out}");
}

#[test]
fn any_prefix_bound_to_xacro_works_and_no_declaration_is_left() {
    let text = "<robot name=\"r\" xmlns:x=\"http://ros.org/wiki/xacro\" xmlns:gz=\"http://gazebosim.org\">\
                <x:property name=\"a\" value=\"2\"/><gz:plugin v=\"${a}\"/></robot>";
    let out = expand_files(&[("m.xacro", text)], &XacroOptions::default()).unwrap();
    assert_eq!(
        out,
        "<robot name=\"r\" xmlns:gz=\"http://gazebosim.org\">\n  <gz:plugin v=\"2\"/>\n</robot>\n"
    );
}

#[test]
fn comments_before_directives_are_dropped_others_kept() {
    let out = expand(
        "  <!-- the macro's documentation -->\n  <xacro:macro name=\"m\" params=\"\"><a/></xacro:macro>\n\n  <!-- kept: a blank line follows -->\n\n  <xacro:m/>\n  <!-- kept too -->\n  <b/>",
    );
    assert_eq!(
        out,
        "<robot name=\"r\">\n  <!-- kept: a blank line follows -->\n  <a/>\n  <!-- kept too -->\n  <b/>\n</robot>\n"
    );
}

#[test]
fn eval_comments_evaluate_until_switched_off() {
    let out = expand(
        "<xacro:property name=\"a\" value=\"1\"/>\n<!-- xacro:eval-comments -->\n<!-- a=${a} -->\n<x/>\n<!-- a=${a} -->",
    );
    assert_eq!(
        out,
        "<robot name=\"r\">\n  <!-- a=1 -->\n  <x/>\n  <!-- a=${a} -->\n</robot>\n"
    );
}

#[test]
fn load_reads_the_chain_of_the_expansion() {
    let text = doc("<xacro:macro name=\"rev\" params=\"i parent child z\">\
           <link name=\"${child}\"/>\
           <joint name=\"j${i}\" type=\"revolute\"><parent link=\"${parent}\"/><child link=\"${child}\"/>\
             <origin xyz=\"0 0 ${z}\" rpy=\"0 0 0\"/><axis xyz=\"0 0 1\"/>\
             <limit lower=\"${-pi}\" upper=\"${pi}\" effort=\"1\" velocity=\"1\"/></joint>\
         </xacro:macro>\
         <link name=\"base\"/><xacro:rev i=\"1\" parent=\"base\" child=\"l1\" z=\"0.5\"/>\
         <xacro:rev i=\"2\" parent=\"l1\" child=\"l2\" z=\"0.25\"/>");
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("two.urdf.xacro");
    fs::write(&path, text).unwrap();
    let model = load_xacro(&path, &XacroOptions::default(), None, None).unwrap();
    assert_eq!(model.dof(), 2);
    assert_eq!(model.joints()[1].name, "j2");
    assert_eq!(model.joints()[1].origin.translation.vector.z, 0.25);
    assert_eq!(model.joints()[0].limits.upper, std::f64::consts::PI);
}
