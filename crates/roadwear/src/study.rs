//! Sweeps over roughness, crossfall and speed, as the paper's Table 5-1.
