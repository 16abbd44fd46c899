//! Road-wear criteria from station forces (MODEL.md 4).
