"""The tensorial model on 2+1-D lattices (a vertical leg and four or six inclined legs per grain)."""
