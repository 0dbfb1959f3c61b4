"""locosoil.diagrams"""
