"""locosoil.systems"""
