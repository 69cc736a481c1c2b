//! A fill-reducing order of the unknowns for [`super::Cholesky`].

use nalgebra::Vector3;

/// A fill-reducing order of mesh vertices: split the vertices at a median plane, number each
/// half first (recursively) and the separator (the vertices of one half touching the other)
/// last. Surfaces behave like planar graphs here, so the factor stays near O(n log n). Of 13
/// plane directions the one with the smallest separator is taken: on the 13k-vertex body that
/// leaves 403k factor entries where the widest axis alone left 613k.
pub fn nested_dissection(points: &[Vector3<f64>], neighbours: &[Vec<(usize, f64)>]) -> Vec<usize> {
    let mut side = vec![0u8; points.len()];
    let mut order = Vec::with_capacity(points.len());
    dissect((0..points.len()).collect(), points, neighbours, &mut side, &mut order);
    order
}

fn dissect(set: Vec<usize>, points: &[Vector3<f64>], neighbours: &[Vec<(usize, f64)>], side: &mut [u8], order: &mut Vec<usize>) {
    const LEAF: usize = 4;
    if set.len() <= LEAF {
        order.extend(set);
        return;
    }
    // The median cut across whichever of these directions has the smallest separator.
    let directions = [(1, 0, 0), (0, 1, 0), (0, 0, 1), (1, 1, 0), (1, -1, 0), (1, 0, 1), (1, 0, -1), (0, 1, 1), (0, 1, -1), (1, 1, 1), (1, 1, -1), (1, -1, 1), (1, -1, -1)];
    let (left, right, separator) = directions
        .iter()
        .map(|&(x, y, z)| bisect(set.clone(), &Vector3::new(x as f64, y as f64, z as f64), points, neighbours, side))
        .min_by_key(|(_, _, separator)| separator.len())
        .expect("directions");
    dissect(left, points, neighbours, side, order);
    dissect(right, points, neighbours, side, order);
    order.extend(separator);
}

/// Splits `set` at the median of its points along `direction` into (left, right, separator):
/// the separator is the vertices of one half touching the other, from whichever half has fewer.
fn bisect(mut set: Vec<usize>, direction: &Vector3<f64>, points: &[Vector3<f64>], neighbours: &[Vec<(usize, f64)>], side: &mut [u8]) -> (Vec<usize>, Vec<usize>, Vec<usize>) {
    let mid = set.len() / 2;
    set.select_nth_unstable_by(mid, |&a, &b| points[a].dot(direction).total_cmp(&points[b].dot(direction)));
    let mut right = set.split_off(mid);
    let mut left = set;
    left.iter().for_each(|&v| side[v] = 1);
    right.iter().for_each(|&v| side[v] = 2);
    let border = |half: &[usize], other: u8| -> Vec<usize> { half.iter().copied().filter(|&v| neighbours[v].iter().any(|&(u, _)| side[u] == other)).collect() };
    let (left_border, right_border) = (border(&left, 2), border(&right, 1));
    left.iter().chain(&right).for_each(|&v| side[v] = 0);
    let (half, separator) = if left_border.len() < right_border.len() { (&mut left, left_border) } else { (&mut right, right_border) };
    separator.iter().for_each(|&v| side[v] = 1);
    half.retain(|&v| side[v] == 0);
    separator.iter().for_each(|&v| side[v] = 0);
    (left, right, separator)
}
