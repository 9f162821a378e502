//! Discrete vertex-model shells (issue: discrete VM shells). Built in its own modules below.
