"""The core: model → problem → formulation → solver → SolveResult, the registries and compilation."""
