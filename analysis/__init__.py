"""locosoil.analysis"""
