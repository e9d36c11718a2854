//! Error tests: every error is one line naming the file, the line and the
//! construct; the bounds stop runaway inputs.

use super::tests::{doc, expand_files};
use super::*;
use std::fs;

/// The error of expanding `files` (the first is the top file).
fn error_of(files: &[(&str, &str)], opts: &XacroOptions) -> String {
    let e = expand_files(files, opts).expect_err("expected an error");
    let text = e.to_string();
    assert!(!text.contains('\n'), "not one line: {text}");
    text
}

fn error(inner: &str) -> String {
    error_of(&[("arm.urdf.xacro", &doc(inner))], &XacroOptions::default())
}

// `doc()` puts `inner` on line 2.
#[test]
fn unknown_macro_names_file_line_and_tag() {
    let e = error("  <link name=\"a\"/>\n  <xacro:wheel radius=\"1\"/>");
    assert!(
        e.ends_with("arm.urdf.xacro:3: unknown macro `xacro:wheel` (no xacro directive or macro of that name is defined at this point)"),
        "{e}"
    );
}

#[test]
fn unknown_property_substitution_and_argument() {
    let e = error("<v x=\"${width * 2}\"/>");
    assert!(
        e.contains("arm.urdf.xacro:2: unknown property `width` in `width * 2`"),
        "{e}"
    );
    let e = error("\n<v x=\"$(foo bar)\"/>");
    assert!(e.contains("arm.urdf.xacro:3: unknown substitution `$(foo bar)`"), "{e}");
    let e = error("<v x=\"$(arg side)\"/>");
    assert!(
        e.contains("arm.urdf.xacro:2: unknown argument `$(arg side)`") && e.contains("--xacro-arg side=VALUE"),
        "{e}"
    );
}

#[test]
fn expression_errors_name_the_expression() {
    let e = error("<v x=\"${1/0}\"/>");
    assert!(
        e.contains("arm.urdf.xacro:2: expression `1/0`: division by zero"),
        "{e}"
    );
    let e = error("<v x=\"${1 +}\"/>");
    assert!(e.contains("arm.urdf.xacro:2: expression `1 +`"), "{e}");
    let e = error("<v x=\"${'a' + 1}\"/>");
    assert!(e.contains("unsupported operand types for +: 'str' and 'int'"), "{e}");
    let e = error("<v x=\"${sqrt(-1)}\"/>");
    assert!(e.contains("math domain error"), "{e}");
    let e = error("<v x=\"${2**100}\"/>");
    assert!(e.contains("integer overflow"), "{e}");
    let e = error("<v x=\"${unclosed\"/>");
    assert!(e.contains("substitution `${unclosed`: is not closed"), "{e}");
    let e = error("<v x=\"${'x' * 10**7}\"/>");
    assert!(e.contains("result longer than"), "{e}");
    // An empty sequence times a huge count is empty at once.
    assert!(error("<v x=\"${([] * 10**18)[0]}\"/>").contains("index out of range"));
}

#[test]
fn errors_inside_macros_name_the_call() {
    let e = error("<xacro:macro name=\"m\" params=\"a\">\n<v x=\"${a + b}\"/></xacro:macro>\n<xacro:m a=\"1\"/>");
    assert!(
        e.contains("arm.urdf.xacro:3: unknown property `b` in `a + b` (in macro `xacro:m` called at ")
            && e.ends_with("arm.urdf.xacro:4)"),
        "{e}"
    );
}

#[test]
fn macro_calls_that_do_not_fit() {
    let m = "<xacro:macro name=\"m\" params=\"a *blk\"><xacro:insert_block name=\"blk\"/></xacro:macro>\n";
    let e = error(&format!("{m}<xacro:m a=\"1\" b=\"2\"><x/></xacro:m>"));
    assert!(
        e.contains("arm.urdf.xacro:3: macro call `xacro:m`: unknown parameter `b` (parameters: a *blk)"),
        "{e}"
    );
    let e = error(&format!("{m}<xacro:m><x/></xacro:m>"));
    assert!(e.contains("macro call `xacro:m`: missing parameter(s): a"), "{e}");
    let e = error(&format!("{m}<xacro:m a=\"1\"/>"));
    assert!(e.contains("no element left for block parameter `*blk`"), "{e}");
    let e = error(&format!("{m}<xacro:m a=\"1\"><x/><y/></xacro:m>"));
    assert!(e.contains("unused block <y>"), "{e}");
    let e = error("<xacro:insert_block name=\"nothing\"/>");
    assert!(e.contains("`xacro:insert_block`: no block `nothing`"), "{e}");
}

#[test]
fn circular_properties() {
    let e =
        error("<xacro:property name=\"a\" value=\"${b}\"/><xacro:property name=\"b\" value=\"${a}\"/><v x=\"${a}\"/>");
    assert!(
        e.contains("arm.urdf.xacro:2: circular property definition: a -> b -> a"),
        "{e}"
    );
}

#[test]
fn include_cycle_names_the_chain() {
    let a = doc("<xacro:include filename=\"b.xacro\"/>");
    let b = doc("\n<xacro:include filename=\"a.xacro\"/>");
    let e = error_of(&[("a.xacro", &a), ("b.xacro", &b)], &XacroOptions::default());
    assert!(e.contains("b.xacro:3: include cycle: "), "{e}");
    let chain = e.split("include cycle: ").nth(1).unwrap();
    let files: Vec<&str> = chain.split(" -> ").map(|f| f.rsplit('/').next().unwrap()).collect();
    assert_eq!(files, ["a.xacro", "b.xacro", "a.xacro"], "{e}");
}

#[test]
fn missing_file_and_package() {
    let e = error("<xacro:include filename=\"nowhere.xacro\"/>");
    assert!(e.contains("arm.urdf.xacro:2: `nowhere.xacro`: cannot include"), "{e}");
    let e = error("<xacro:include filename=\"$(find no_such_pkg)/urdf/x.xacro\"/>");
    assert!(
        e.contains("arm.urdf.xacro:2: package `no_such_pkg` not found for `$(find no_such_pkg)`: pass --package no_such_pkg=DIR"),
        "{e}"
    );
    let opts = XacroOptions {
        search_packages: false,
        ..XacroOptions::default()
    };
    let e = error_of(&[("m.xacro", &doc("<v x=\"$(find other)\"/>"))], &opts);
    assert!(e.ends_with("pass --package other=DIR"), "{e}");
}

#[test]
fn malformed_xml_names_the_line() {
    let e = error_of(
        &[("bad.xacro", "<robot>\n  <link>\n</robot>\n")],
        &XacroOptions::default(),
    );
    assert!(
        e.contains("bad.xacro:3: malformed XML: ") && e.contains("</robot>"),
        "{e}"
    );
    let e = error_of(
        &[("ent.xacro", "<robot>\n<v x=\"&nbsp;\"/>\n</robot>")],
        &XacroOptions::default(),
    );
    assert!(e.contains("ent.xacro:2: malformed XML: ") && e.contains("nbsp"), "{e}");
    let e = error_of(
        &[("ent.xacro", "<robot>\n\n<t>&nbsp;</t>\n</robot>")],
        &XacroOptions::default(),
    );
    assert!(e.contains("ent.xacro:3: malformed XML: unknown entity `&nbsp;`"), "{e}");
}

#[test]
fn includes_cannot_leave_their_package_or_read_special_files() {
    let dir = tempfile::tempdir().unwrap();
    fs::create_dir_all(dir.path().join("pkg/urdf")).unwrap();
    fs::write(dir.path().join("secret.xacro"), doc("<secret/>")).unwrap();
    let main = dir.path().join("pkg/urdf/main.xacro");
    let mut opts = XacroOptions::default();
    opts.packages.insert("pkg".into(), dir.path().join("pkg"));
    for spec in ["$(find pkg)/../secret.xacro", "package://pkg/../secret.xacro"] {
        fs::write(&main, doc(&format!("<xacro:include filename=\"{spec}\"/>"))).unwrap();
        let e = expand_file(&main, &opts).unwrap_err().to_string();
        assert!(e.contains("leaves the folder of package `pkg`"), "{spec}: {e}");
    }
    // A FIFO is never opened as an include (it could block or never end).
    let fifo = dir.path().join("pkg/urdf/fifo.xacro");
    rustix::fs::mkfifoat(rustix::fs::CWD, &fifo, rustix::fs::Mode::from_raw_mode(0o600)).unwrap();
    fs::write(&main, doc("<xacro:include filename=\"fifo.xacro\"/>")).unwrap();
    let e = expand_file(&main, &opts).unwrap_err().to_string();
    assert!(e.contains("is not a regular file"), "{e}");
    fs::write(&main, doc("<xacro:include filename=\"/dev/zero\"/>")).unwrap();
    let e = expand_file(&main, &opts).unwrap_err().to_string();
    assert!(e.contains("is not a regular file"), "{e}");
}

#[test]
fn recursion_and_size_are_bounded() {
    // A macro that calls itself for ever.
    let e = error("<xacro:macro name=\"m\" params=\"\"><xacro:m/></xacro:macro><xacro:m/>");
    assert!(
        e.contains(&format!(
            "macro calls nested in `xacro:m` exceeds the limit of {MAX_MACRO_DEPTH} levels"
        )),
        "{e}"
    );
    // A chain of includes deeper than the bound.
    let n = MAX_INCLUDE_DEPTH + 2;
    let texts: Vec<(String, String)> = (0..n)
        .map(|i| {
            (
                format!("f{i}.xacro"),
                doc(&format!("<xacro:include filename=\"f{}.xacro\"/>", i + 1)),
            )
        })
        .chain(std::iter::once((format!("f{n}.xacro"), doc("<end/>"))))
        .collect();
    let files: Vec<(&str, &str)> = texts.iter().map(|(a, b)| (a.as_str(), b.as_str())).collect();
    let e = error_of(&files, &XacroOptions::default());
    assert!(
        e.contains(&format!(
            "nested includes exceeds the limit of {MAX_INCLUDE_DEPTH} levels"
        )),
        "{e}"
    );
    // Doubling macros: 2^40 elements are stopped by the element bound.
    let mut inner = String::from("<xacro:macro name=\"m0\" params=\"\"><l/></xacro:macro>");
    for i in 1..=40 {
        inner.push_str(&format!(
            "<xacro:macro name=\"m{i}\" params=\"\"><xacro:m{j}/><xacro:m{j}/></xacro:macro>",
            j = i - 1
        ));
    }
    inner.push_str("<xacro:m40/>");
    let small = XacroOptions {
        limits: Limits {
            elements: 1000,
            ..Limits::default()
        },
        ..XacroOptions::default()
    };
    let e = error_of(&[("m.xacro", &doc(&inner))], &small);
    assert!(
        e.contains("the number of expanded elements exceeds the limit of 1000"),
        "{e}"
    );
    // Doubling text through properties stops at the value bound.
    let mut props = String::from("<xacro:property name=\"p0\" value=\"xxxxxxxxxxxxxxxx\"/>");
    for i in 1..=40 {
        props.push_str(&format!(
            "<xacro:property name=\"p{i}\" value=\"${{p{j}}}${{p{j}}}\"/>",
            j = i - 1
        ));
    }
    props.push_str("<v x=\"${p40}\"/>");
    let e = error(&props);
    assert!(e.contains("exceeds the limit of") || e.contains("longer than"), "{e}");
}

#[test]
fn work_without_output_is_bounded() {
    // 2^30 calls of a macro that produces nothing: stopped by the step bound.
    let mut inner =
        String::from("<xacro:macro name=\"m0\" params=\"\"><xacro:property name=\"q\" value=\"1\"/></xacro:macro>");
    for i in 1..=30 {
        inner.push_str(&format!(
            "<xacro:macro name=\"m{i}\" params=\"\"><xacro:m{j}/><xacro:m{j}/></xacro:macro>",
            j = i - 1
        ));
    }
    inner.push_str("<xacro:m30/>");
    let opts = XacroOptions {
        limits: Limits {
            steps: 100_000,
            ..Limits::default()
        },
        ..XacroOptions::default()
    };
    let e = error_of(&[("m.xacro", &doc(&inner))], &opts);
    assert!(
        e.contains("the expansion's work exceeds the limit of 100000 steps"),
        "{e}"
    );
}

#[test]
fn directives_missing_attributes_and_unsupported_parts() {
    let e = error("<xacro:property value=\"1\"/>");
    assert!(
        e.contains("arm.urdf.xacro:2: `xacro:property`: the `name` attribute is missing"),
        "{e}"
    );
    let e = error("<xacro:if><a/></xacro:if>");
    assert!(e.contains("`xacro:if`: the `value` attribute is missing"), "{e}");
    let e = error("<xacro:if value=\"maybe\"><a/></xacro:if>");
    assert!(
        e.contains("`xacro:if`: value=\"maybe\" evaluated to 'maybe', which is not a boolean"),
        "{e}"
    );
    let e = error("<xacro:include filename=\"*.xacro\"/>");
    assert!(
        e.contains("`xacro:include`: the glob pattern in `*.xacro` is not supported"),
        "{e}"
    );
    let e = error("<v x=\"${xacro.load_yaml('a.yaml')}\"/>");
    assert!(e.contains("xacro.load_yaml() is not supported"), "{e}");
    let e = error("<xacro:property name=\"1bad\" value=\"1\"/>");
    assert!(e.contains("name `1bad` is not a valid Python identifier"), "{e}");
}
