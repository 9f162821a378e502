//! Derived products the figures plot (minimum lines, curves over Γ, ...), built on [`super::solve`].
