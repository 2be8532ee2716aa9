# OpenVDB grids for the coverage and intersection terms (issue 6). Empty so far.
