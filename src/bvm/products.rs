//! Products of the BVM shells used by the figures (filled in by the shell-figures work).
