//! The built-in file browser, for systems where rfd shows no dialog (no desktop portal or
//! zenity): a modal window with a path field to type into, the folder's listing (`..`,
//! subfolders, the files of the kinds asked for), the recent files, and Open (or Save) and
//! Cancel. It serves every [`DialogKind`]: Open, environment maps, Save scene as, Screenshot.

use std::path::{Path, PathBuf};

use egui::{Key, RichText};

use super::command::{AppCommand, Pending};
use super::dialogs::{self, DialogKind};
use super::{Workbench, log};

/// The files each kind lists (lower case; patch text is `.txt`).
pub fn extensions(kind: DialogKind) -> &'static [&'static str] {
    match kind {
        DialogKind::Open => &["igs", "iges", "stp", "step", "toml", "obj", "ffmodel", "txt", "bez", "hdr", "exr"],
        DialogKind::Environment => &["hdr", "exr"],
        DialogKind::Screenshot => &["png", "exr"],
        DialogKind::SaveScene => &["toml"],
    }
}

const FOCUS_FRAMES: u8 = 10;

/// The built-in browser's state while it is open.
pub struct FileBrowser {
    pub kind: DialogKind,
    /// The folder listed (relative paths in the field are taken from it).
    pub dir: PathBuf,
    /// The path field: typed into, or filled by a click on a file.
    pub path: String,
    /// The folder's subfolders and files of [`extensions`], folders first, by name.
    entries: Vec<(String, bool)>,
    /// Why the folder could not be listed or the path not taken.
    pub error: Option<String>,
    /// Frames left in which the path field asks for the keys (a new window's first frame
    /// may not give them).
    focus: u8,
}

impl FileBrowser {
    /// A browser for `kind` listing `dir`, its path field holding `file` (a proposed name to
    /// save to) or empty.
    pub fn new(kind: DialogKind, dir: PathBuf, file: Option<PathBuf>) -> FileBrowser {
        let path = file.map(|f| f.display().to_string()).unwrap_or_default();
        let mut b =
            FileBrowser { kind, dir: PathBuf::new(), path, entries: Vec::new(), error: None, focus: FOCUS_FRAMES };
        b.enter(dir);
        b
    }

    fn saves(&self) -> bool {
        matches!(self.kind, DialogKind::Screenshot | DialogKind::SaveScene)
    }

    /// Lists `dir` (made absolute); an unreadable folder keeps the listing empty and says why.
    pub fn enter(&mut self, dir: PathBuf) {
        let dir = std::fs::canonicalize(&dir).unwrap_or(dir);
        self.entries.clear();
        self.error = None;
        match std::fs::read_dir(&dir) {
            Ok(rd) => {
                let wanted = extensions(self.kind);
                for e in rd.flatten() {
                    let name = e.file_name().to_string_lossy().into_owned();
                    if name.starts_with('.') {
                        continue;
                    }
                    // Links are followed: a link to a folder is a folder.
                    let is_dir = e.path().is_dir();
                    let ext = Path::new(&name).extension().and_then(|x| x.to_str()).map(str::to_ascii_lowercase);
                    if is_dir || ext.is_some_and(|x| wanted.contains(&x.as_str())) {
                        self.entries.push((name, is_dir));
                    }
                }
                self.entries.sort_by(|a, b| b.1.cmp(&a.1).then_with(|| a.0.to_lowercase().cmp(&b.0.to_lowercase())));
            }
            Err(e) => self.error = Some(format!("cannot list {}: {e}", dir.display())),
        }
        self.dir = dir;
    }

    /// The names listed now, folders ending in `/`.
    pub fn listing(&self) -> Vec<String> {
        self.entries.iter().map(|(n, d)| if *d { format!("{n}/") } else { n.clone() }).collect()
    }

    /// The path field as a path: `~` is the home folder, a relative path is in the folder listed.
    fn typed(&self) -> PathBuf {
        let t = self.path.trim();
        let p = match t.strip_prefix('~') {
            Some(rest) if rest.is_empty() || rest.starts_with('/') => {
                dialogs::home_dir().join(rest.trim_start_matches('/'))
            }
            _ => PathBuf::from(t),
        };
        if p.is_absolute() { p } else { self.dir.join(p) }
    }

    /// Takes the path field: a folder is entered (`None`); a file to open must exist; a file
    /// to save needs an existing folder (and gets the kind's extension if it has none).
    pub fn accept(&mut self) -> Option<PathBuf> {
        if self.path.trim().is_empty() {
            self.error = Some("type a file name or click a file".into());
            return None;
        }
        let p = self.typed();
        if p.is_dir() {
            self.enter(p);
            self.path.clear();
            return None;
        }
        if !self.saves() {
            if p.is_file() {
                return Some(p);
            }
            self.error = Some(format!("{}: no such file", p.display()));
            return None;
        }
        let p = if p.extension().is_none() { p.with_extension(extensions(self.kind)[0]) } else { p };
        match p.parent() {
            Some(d) if d.is_dir() => Some(p),
            _ => {
                self.error = Some(format!("{}: the folder does not exist", p.display()));
                None
            }
        }
    }

    /// Draws the browser; `Some` once it is answered (`None` inside: cancelled).
    pub fn ui(&mut self, ctx: &egui::Context, recent: &[PathBuf]) -> Option<Option<PathBuf>> {
        let mut answer = None;
        let (title, ok) = match self.kind {
            DialogKind::Open => ("Open a model or scene", "Open"),
            DialogKind::Environment => ("Open an environment map", "Open"),
            DialogKind::Screenshot => ("Save the screenshot as", "Save"),
            DialogKind::SaveScene => ("Save the scene as", "Save"),
        };
        let mut enter = None;
        egui::Modal::new(egui::Id::unique("file-browser")).show(ctx, |ui| {
            ui.set_width(560.0);
            ui.heading(title);
            ui.horizontal(|ui| {
                let label = ui.label("path");
                let field = egui::TextEdit::singleline(&mut self.path)
                    .hint_text("a file name, or a path (~ is the home folder)")
                    .desired_width(f32::INFINITY);
                let r = ui.add(field).labelled_by(label.id);
                if self.focus > 0 {
                    r.request_focus();
                    self.focus = if r.has_focus() { 0 } else { self.focus - 1 };
                }
                if r.lost_focus() && ui.input(|i| i.key_pressed(Key::Enter)) {
                    answer = self.accept().map(Some);
                    // A folder was entered: the field keeps the keys.
                    self.focus = if answer.is_none() { FOCUS_FRAMES } else { 0 };
                }
            });
            ui.label(RichText::new(self.dir.display().to_string()).weak());
            egui::ScrollArea::vertical().max_height(280.0).auto_shrink([false, true]).show(ui, |ui| {
                if let Some(up) = self.dir.parent()
                    && ui.button("..").on_hover_text("the folder above").clicked()
                {
                    enter = Some(up.to_path_buf());
                }
                for (name, is_dir) in &self.entries {
                    if *is_dir {
                        if ui.button(format!("{name}/")).clicked() {
                            enter = Some(self.dir.join(name));
                        }
                    } else {
                        let r = ui.selectable_label(self.path == *name, name.as_str());
                        if r.clicked() {
                            self.path = name.clone();
                        }
                        if r.double_clicked() {
                            answer = Some(Some(self.dir.join(name)));
                        }
                    }
                }
            });
            let recent: Vec<&PathBuf> = recent
                .iter()
                .filter(|p| {
                    let ext = p.extension().and_then(|x| x.to_str()).map(str::to_ascii_lowercase);
                    ext.is_some_and(|x| extensions(self.kind).contains(&x.as_str()))
                })
                .collect();
            if !self.saves() && !recent.is_empty() {
                ui.separator();
                ui.label("recent");
                for p in recent {
                    if ui.selectable_label(false, p.display().to_string()).clicked() {
                        self.path = p.display().to_string();
                    }
                }
            }
            if let Some(e) = &self.error {
                ui.colored_label(ui.visuals().error_fg_color, e);
            }
            ui.separator();
            ui.horizontal(|ui| {
                if ui.button(ok).clicked() {
                    answer = self.accept().map(Some);
                }
                if ui.button("Cancel").clicked() {
                    answer = Some(None);
                }
            });
        });
        if let Some(d) = enter {
            self.enter(d);
        }
        if answer.is_none() && ctx.input(|i| i.key_pressed(Key::Escape)) {
            answer = Some(None);
        }
        answer
    }
}

impl Workbench {
    /// Opens the built-in browser for `kind`: in the folder of the last file (saves: the
    /// proposed file, the next free numbered name).
    pub fn browse(&mut self, kind: DialogKind) {
        let (dir, file) = match kind {
            DialogKind::Screenshot => {
                let to = dialogs::next_screenshot_path(&dialogs::screenshot_dir());
                (to.parent().map(PathBuf::from), Some(to))
            }
            DialogKind::SaveScene => {
                let to = self.doc.save_path().map(PathBuf::from).unwrap_or_else(|| {
                    let stem = self.doc.path.as_ref().and_then(|p| p.file_stem());
                    let stem = stem.map(|s| s.to_string_lossy().into_owned());
                    let dir = self.doc.path.as_ref().and_then(|p| p.parent()).filter(|d| d.is_dir());
                    let dir = dir.map_or_else(dialogs::home_dir, PathBuf::from);
                    dialogs::next_free_path(&dir, &format!("{}-saved", stem.as_deref().unwrap_or("scene")), "toml")
                });
                (to.parent().map(PathBuf::from), Some(to))
            }
            DialogKind::Open | DialogKind::Environment => {
                (self.settings.recent.first().and_then(|p| p.parent()).map(PathBuf::from), None)
            }
        };
        let dir = dir
            .filter(|d| d.is_dir())
            .unwrap_or_else(|| std::env::current_dir().ok().filter(|d| d.is_dir()).unwrap_or_else(dialogs::home_dir));
        let b = FileBrowser::new(kind, dir, file);
        log(&format!("file browser ({kind:?}) in {}", b.dir.display()));
        self.browser = Some(b);
    }

    /// The built-in browser, while it is open.
    pub(super) fn file_browser(&mut self, ctx: &egui::Context) -> Vec<AppCommand> {
        let Some(b) = &mut self.browser else { return Vec::new() };
        let Some(answer) = b.ui(ctx, &self.settings.recent) else { return Vec::new() };
        let kind = b.kind;
        self.browser = None;
        vec![AppCommand::Chosen(kind, answer)]
    }

    /// A file chosen for `kind` (by a dialog or the browser), or none.
    pub(super) fn chosen(&mut self, kind: DialogKind, chosen: Option<PathBuf>) {
        match (chosen, kind) {
            (None, DialogKind::SaveScene) => {
                self.after_save = None;
                self.status = "not saved: no file chosen".into();
            }
            (Some(p), DialogKind::SaveScene) => {
                let next = self.after_save.take();
                if let (true, Some(p)) = (self.save_to(p), next) {
                    self.drop_edits(p);
                }
            }
            (None, DialogKind::Screenshot) => self.status = "no screenshot: no file chosen".into(),
            (Some(p), DialogKind::Screenshot) => self.request_screenshot(p),
            (None, _) => self.status = "no file chosen".into(),
            (Some(p), _) => self.drop_edits(Pending::Open(p)),
        }
        log(&self.status);
    }
}
