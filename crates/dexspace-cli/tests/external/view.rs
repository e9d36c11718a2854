//! The viewer in a real browser (issue "See it in 3D"): `dexspace view` writes a page for
//! a small map of the paper arm with joint 6 locked at 149°, a plan and a trajectory;
//! headless Chromium (Debian's `chromium`, installed by scripts/install-test-deps.sh)
//! loads it from `file://`, dumps the DOM and takes a screenshot. The page must report
//! `data-status="ready"` with no error, and the screenshot must show the map (many
//! colours where the cubes are) and the viridis colour bar at its fixed place, with
//! the published endpoint colours of viridis.
//!
//! Without Chromium the tests fail (they do not skip): run scripts/install-test-deps.sh.
//! Only `scripts/test` skips them, by `DEXSPACE_SKIP_VIEW=1`, where it cannot install
//! Chromium (not root; never under `CI=true`).
use crate::common;

use common::succeeds;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

/// Window size of the screenshots (CSS px at device scale 1).
pub(crate) const WIDTH: u32 = 1280;
pub(crate) const HEIGHT: u32 = 800;
/// Browser time the page gets before the DOM is dumped and the screenshot taken (ms).
const VIRTUAL_TIME_BUDGET_MS: u32 = 5000;
/// A browser run that takes longer than this has hung.
const BROWSER_TIMEOUT: Duration = Duration::from_secs(180);

/// Chromium: `$DEXSPACE_CHROMIUM`, else /usr/bin/chromium, else `chromium` on the PATH.
fn chromium() -> PathBuf {
    let candidates = std::env::var_os("DEXSPACE_CHROMIUM")
        .map(PathBuf::from)
        .into_iter()
        .chain([PathBuf::from("/usr/bin/chromium")])
        .chain(
            std::env::var_os("PATH")
                .map(|p| {
                    std::env::split_paths(&p)
                        .map(|d| d.join("chromium"))
                        .collect::<Vec<_>>()
                })
                .unwrap_or_default(),
        );
    for c in candidates {
        if c.is_file() {
            return c;
        }
    }
    panic!(
        "chromium is missing (looked at $DEXSPACE_CHROMIUM, /usr/bin/chromium and the PATH): \
         run scripts/install-test-deps.sh (as root) to install it"
    );
}

/// Chromium's flags, one a line; Python's viewer tests (python/tests/chromium.py)
/// read the same file.
const CHROMIUM_FLAGS: &str = include_str!("chromium-flags.txt");

pub(crate) struct BrowserRun {
    pub(crate) stdout: String,
    pub(crate) stderr: String,
}

/// Runs headless Chromium on `url` with `extra` flags (e.g. `--dump-dom`, `--screenshot=…`).
pub(crate) fn browse(url: &str, profile: &Path, extra: &[String]) -> BrowserRun {
    let mut child = Command::new(chromium())
        .args(CHROMIUM_FLAGS.lines())
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg(format!("--window-size={WIDTH},{HEIGHT}"))
        .arg(format!("--virtual-time-budget={VIRTUAL_TIME_BUDGET_MS}"))
        .args(extra)
        .arg(url)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("chromium starts");
    let stdout = child.stdout.take().unwrap();
    let stderr = child.stderr.take().unwrap();
    let read = |mut r: Box<dyn std::io::Read + Send>| {
        std::thread::spawn(move || {
            let mut s = Vec::new();
            r.read_to_end(&mut s).ok();
            String::from_utf8_lossy(&s).into_owned()
        })
    };
    let (out, err) = (read(Box::new(stdout)), read(Box::new(stderr)));
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            let run = BrowserRun {
                stdout: out.join().unwrap(),
                stderr: err.join().unwrap(),
            };
            assert!(status.success(), "chromium failed ({status}) on {url}: {}", run.stderr);
            return run;
        }
        if start.elapsed() > BROWSER_TIMEOUT {
            child.kill().ok();
            panic!("chromium did not finish {url} within {BROWSER_TIMEOUT:?}");
        }
        std::thread::sleep(Duration::from_millis(100));
    }
}

/// The `data-status` of `<body>` and the text of `#errors` in a DOM dump.
pub(crate) fn page_status(dom: &str) -> (String, String) {
    let status = dom
        .split("<body data-status=\"")
        .nth(1)
        .and_then(|r| r.split('"').next())
        .unwrap_or("(no body status)")
        .to_string();
    let errors = dom
        .split("<pre id=\"errors\">")
        .nth(1)
        .and_then(|r| r.split("</pre>").next())
        .unwrap_or("(no #errors element)")
        .to_string();
    (status, errors)
}

/// Console messages Chromium logged as errors or uncaught exceptions.
pub(crate) fn console_errors(stderr: &str) -> Vec<&str> {
    stderr
        .lines()
        .filter(|l| l.contains(":CONSOLE"))
        .filter(|l| {
            let lower = l.to_ascii_lowercase();
            lower.contains("uncaught") || lower.contains("error")
        })
        .collect()
}

struct Page {
    _dir: tempfile::TempDir,
    dir: PathBuf,
    html: PathBuf,
}

/// A viewer page of a small map (2 m cubes, 27 attitudes) of the paper arm with joint 6
/// locked at 149°, one plan and its trajectory, made by the CLI.
fn page() -> &'static Page {
    static PAGE: OnceLock<Page> = OnceLock::new();
    PAGE.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let p = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
        let (map, plan, traj, html) = (p("j6.dexmap"), p("plan.csv"), p("traj.csv"), p("view.html"));
        succeeds(&[
            "map",
            "--lock",
            "6=149",
            "--voxel",
            "2",
            "--step",
            "120",
            "--samples",
            "20000",
            "--quiet",
            "--out",
            &map,
        ]);
        succeeds(&[
            "plan", "--map", &map, "--start", "0,6,-4", "--goal", "0,-4,2", "--out", &plan,
        ]);
        succeeds(&["follow", "--map", &map, "--plan", &plan, "--out", &traj]);
        let said = succeeds(&[
            "view",
            "--map",
            &map,
            "--plan",
            &plan,
            "--trajectory",
            &traj,
            "--out",
            &html,
        ]);
        assert!(said.contains("1 trajectory"), "{said}");
        Page {
            dir: dir.path().to_path_buf(),
            _dir: dir,
            html: PathBuf::from(html),
        }
    })
}

pub(crate) fn decode_png(path: &Path) -> (u32, u32, Vec<[u8; 3]>) {
    let mut decoder = png::Decoder::new(std::fs::File::open(path).expect("the screenshot exists"));
    decoder.set_transformations(png::Transformations::normalize_to_color8());
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    let channels = info.color_type.samples();
    assert!(channels >= 3, "screenshot is not in colour: {:?}", info.color_type);
    let pixels = buf[..info.buffer_size()]
        .chunks(channels)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    (info.width, info.height, pixels)
}

fn close(a: [u8; 3], b: [u8; 3], tolerance: u8) -> bool {
    a.iter().zip(&b).all(|(x, y)| x.abs_diff(*y) <= tolerance)
}

/// Published viewer colours: viridis at 0, 0.5 and 1 (matplotlib's table: #440154,
/// #21918c, #fde725) and the page background.
const VIRIDIS_0: [u8; 3] = [0x44, 0x01, 0x54];
const VIRIDIS_HALF: [u8; 3] = [0x21, 0x91, 0x8c];
const VIRIDIS_1: [u8; 3] = [0xfd, 0xe7, 0x25];
const BACKGROUND: [u8; 3] = [0xf4, 0xf5, 0xf7];

#[test]
fn viewer_page_renders_the_map_without_errors_in_headless_chromium() {
    if crate::skipped(crate::SKIP_VIEW, "Chromium") {
        return;
    }
    let page = page();
    let shot = page.dir.join("view.png");
    // A click at the window's centre, where the map is: the page must find the cube
    // under it (raycasting the instanced boxes) and show its details.
    let url = format!(
        "file://{}#click={},{}&sample=10",
        page.html.display(),
        WIDTH / 2,
        HEIGHT / 2
    );
    let started = Instant::now();
    let run = browse(
        &url,
        &page.dir.join("profile"),
        &["--dump-dom".to_string(), format!("--screenshot={}", shot.display())],
    );
    eprintln!("chromium: {:.1} s", started.elapsed().as_secs_f64());
    let (status, errors) = page_status(&run.stdout);
    assert_eq!(errors.trim(), "", "the page reported errors");
    assert_eq!(status, "ready", "the page did not finish drawing");
    let console = console_errors(&run.stderr);
    assert!(console.is_empty(), "console errors: {console:#?}");
    // The page's own text: the title and the cube count of this map.
    assert!(run.stdout.contains("paper-7r, joint 6 locked at 149°"));
    assert!(run.stdout.contains("cubes shown"));
    assert!(run.stdout.contains("(pinned:"), "the click found no cube");
    assert!(run.stdout.contains("attitudes reached"), "no cube details shown");
    assert!(
        run.stdout.contains(r#"id="sample-value">11 of "#),
        "the trajectory slider is not at sample 11"
    );

    let (w, h, px) = decode_png(&shot);
    assert_eq!((w, h), (WIDTH, HEIGHT));
    let at = |x: u32, y: u32| px[(y * w + x) as usize];
    // The colour bar (CSS: right 20 px, top 80 px, 22 × 240 px inside a 1 px border):
    // yellow at the top, teal in the middle, purple at the bottom, a gradient between.
    let x = WIDTH - 20 - 1 - 11;
    assert!(close(at(x, 83), VIRIDIS_1, 16), "colour bar top {:?}", at(x, 83));
    assert!(
        close(at(x, 200), VIRIDIS_HALF, 16),
        "colour bar middle {:?}",
        at(x, 200)
    );
    assert!(close(at(x, 316), VIRIDIS_0, 16), "colour bar bottom {:?}", at(x, 316));
    let bar: std::collections::HashSet<[u8; 3]> = (83..317).map(|y| at(x, y)).collect();
    assert!(bar.len() > 100, "colour bar has only {} colours", bar.len());
    // The map: the middle of the window (right of the control panel, left of the
    // cube details at the bottom right) is mostly drawn, in many shades, with both
    // ends of viridis (this map has D = 0 cubes and D ≈ 0.5 cubes) under the lighting.
    let region: Vec<[u8; 3]> = (60..HEIGHT - 60)
        .flat_map(|y| (320..WIDTH - 400).map(move |x| (x, y)))
        .map(|(x, y)| at(x, y))
        .collect();
    let drawn = region.iter().filter(|p| !close(**p, BACKGROUND, 3)).count();
    assert!(
        drawn * 5 > region.len(),
        "only {drawn} of {} pixels drawn: the map is missing",
        region.len()
    );
    let shades: std::collections::HashSet<[u8; 3]> = region.iter().map(|p| p.map(|c| c / 4)).collect();
    assert!(shades.len() > 300, "only {} distinct colours in the map", shades.len());
    let purple = region.iter().filter(|p| p[2] > p[1] + 40 && p[0] > p[1] + 20).count();
    let teal = region.iter().filter(|p| p[1] > p[0] + 40 && p[2] > p[0] + 20).count();
    assert!(purple > 2000 && teal > 2000, "purple {purple}, teal {teal} pixels");
}

#[test]
fn an_error_in_the_page_is_detected() {
    if crate::skipped(crate::SKIP_VIEW, "Chromium") {
        return;
    }
    // The same page with a script error: the check above must see it.
    let page = page();
    let html = std::fs::read_to_string(&page.html).unwrap();
    let broken = page.dir.join("broken.html");
    std::fs::write(
        &broken,
        html.replace("</body>", "<script>noSuchFunction();</script>\n</body>"),
    )
    .unwrap();
    let run = browse(
        &format!("file://{}", broken.display()),
        &page.dir.join("profile-broken"),
        &["--dump-dom".to_string()],
    );
    let (status, errors) = page_status(&run.stdout);
    assert_eq!(status, "error");
    assert!(errors.contains("noSuchFunction"), "{errors}");
    assert!(!console_errors(&run.stderr).is_empty(), "{}", run.stderr);
}

/// `dexspace view` with bad input: exit 2, one line naming the file, no page written.
fn refuses(args: &[&str], needles: &[&str], out: &Path) {
    let run = Command::new(env!("CARGO_BIN_EXE_dexspace"))
        .args(args)
        .output()
        .expect("the dexspace binary runs");
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(2), "{args:?}: {stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    for needle in needles {
        assert!(stderr.contains(needle), "`{needle}` not in: {stderr}");
    }
    assert!(!out.exists(), "{} was written", out.display());
}

#[test]
fn view_refuses_a_trajectory_that_is_not_of_the_maps_arm() {
    let page = page();
    let p = |name: &str| page.dir.join(name).to_str().unwrap().to_string();
    let out = page.dir.join("refused.html");
    let out_text = out.to_str().unwrap();
    // A plan is not a trajectory: its header is named.
    refuses(
        &[
            "view",
            "--map",
            &p("j6.dexmap"),
            "--trajectory",
            &p("plan.csv"),
            "--out",
            out_text,
        ],
        &["plan.csv", "line 1", "header"],
        &out,
    );
    // One joint value changed by 10°: the row's tool position no longer matches FK.
    let text = std::fs::read_to_string(p("traj.csv")).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let mut fields: Vec<String> = lines[3].split(',').map(str::to_string).collect();
    // Columns s,t,x,y,z,alpha,beta,gamma, then j1 … j7 with j6 locked.
    let q1: f64 = fields[8].parse().unwrap();
    fields[8] = (q1 + 10.0).to_string();
    lines[3] = fields.join(",");
    let moved = page.dir.join("moved.csv");
    std::fs::write(&moved, lines.join("\n")).unwrap();
    refuses(
        &[
            "view",
            "--map",
            &p("j6.dexmap"),
            "--trajectory",
            moved.to_str().unwrap(),
            "--out",
            out_text,
        ],
        &["moved.csv", "line 4", "FK"],
        &out,
    );
    // The locked joint's column away from the lock value (149°): the joint is named.
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let mut fields: Vec<String> = lines[2].split(',').map(str::to_string).collect();
    fields[13] = "150".to_string();
    lines[2] = fields.join(",");
    let unlocked = page.dir.join("unlocked.csv");
    std::fs::write(&unlocked, lines.join("\n")).unwrap();
    refuses(
        &[
            "view",
            "--map",
            &p("j6.dexmap"),
            "--trajectory",
            unlocked.to_str().unwrap(),
            "--out",
            out_text,
        ],
        &["unlocked.csv", "line 3", "joint 6 `j6` is locked at 149°", "150°"],
        &out,
    );
    // A missing output directory is named before anything is read.
    let nowhere = page.dir.join("no/such/dir/v.html");
    refuses(
        &["view", "--map", &p("j6.dexmap"), "--out", nowhere.to_str().unwrap()],
        &["--out", "does not exist"],
        &nowhere,
    );
}
