//! Integration tests: one binary (`autotests = false`) that runs the real `fdem` executable.
