//! Profile files: CSV and ERD.
