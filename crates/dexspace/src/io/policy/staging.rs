//! Staging: a command's outputs collected on its thread and put in place together
//! ([`staged`]), or at once ([`unstaged`]).

use super::{IoError, OutputSet, Staged};
use std::path::PathBuf;

thread_local! {
    /// The set that [`staged`] collects this thread's outputs into, if one runs.
    static STAGING: std::cell::RefCell<Option<OutputSet>> = const { std::cell::RefCell::new(None) };
}

/// Runs `f` with every output written *on this thread* through the policy
/// ([`write`], [`write_judged`], [`write_via_path`] and the writers built on them:
/// maps, tables, figures, reports) staged into one [`OutputSet`] instead of put in
/// place; if `f` succeeds the set is committed and the paths written are returned
/// with its value, in the order written. If `f` fails (or panics) nothing at any
/// final path has changed and the temporary files are removed. Each staged output
/// is still judged when written, so refusals come as early as without a set.
///
/// Inside a running `staged` (nested), `f` just joins the outer set and the
/// returned list is empty. Outputs that must land at once whatever happens later
/// (checkpoints, caches) are written inside [`unstaged`].
pub fn staged<T, E: From<IoError>>(f: impl FnOnce() -> Result<T, E>) -> Result<(T, Vec<PathBuf>), E> {
    if STAGING.with(|s| s.borrow().is_some()) {
        return f().map(|v| (v, Vec::new()));
    }
    /// Removes the set on the way out, also on a panic; dropping it removes its temporaries.
    struct Scope;
    impl Drop for Scope {
        fn drop(&mut self) {
            STAGING.with(|s| s.borrow_mut().take());
        }
    }
    STAGING.with(|s| *s.borrow_mut() = Some(OutputSet::new()));
    let scope = Scope;
    let value = f()?;
    let set = STAGING.with(|s| s.borrow_mut().take()).unwrap_or_default();
    drop(scope);
    Ok((value, set.commit()?))
}

/// Runs `f` with outputs put in place at once even inside [`staged`] (for
/// checkpoints and caches a later failure must not take back).
pub fn unstaged<T>(f: impl FnOnce() -> T) -> T {
    struct Restore(Option<OutputSet>);
    impl Drop for Restore {
        fn drop(&mut self) {
            if let Some(set) = self.0.take() {
                STAGING.with(|s| *s.borrow_mut() = Some(set));
            }
        }
    }
    let _restore = Restore(STAGING.with(|s| s.borrow_mut().take()));
    f()
}

/// Adds `staged` to this thread's [`staged`] set; gives it back if none runs.
pub(super) fn stage_in_scope(staged: Staged) -> Result<Option<Staged>, IoError> {
    STAGING.with(|s| match s.borrow_mut().as_mut() {
        Some(set) => {
            set.duplicate(&staged.shown)?;
            set.staged.push(staged);
            Ok(None)
        }
        None => Ok(Some(staged)),
    })
}

pub(super) fn staging() -> bool {
    STAGING.with(|s| s.borrow().is_some())
}
