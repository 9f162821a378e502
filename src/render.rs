//! Pictures of shells: an orthographic, flat-shaded painter's-algorithm renderer to PNG
//! (filled in by the shell-figures work).
