"""The paper grainstress implements (Claudin, Bouchaud, Cates & Wittmer, Phys. Rev. E 57, 4441, 1998) as data:
its equations' LaTeX labels and published numbers (:mod:`.equations`), which every layer cites — the
observables' long_names, the models' derived variables, the report's legends — so it sits below them all."""
