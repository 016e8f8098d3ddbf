//! The paper's planners: MRPP (visibility graph), CA and OCA (central-baseline reduced graphs).
