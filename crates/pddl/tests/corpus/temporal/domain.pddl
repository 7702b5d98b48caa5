;; Battery-powered delivery robots: a temporal numeric domain. Moving takes distance/speed
;; and drains the battery; charging takes as long as the planner chooses (a duration
;; inequality) and restores charge in proportion to ?duration; deliveries need the shop to
;; be open (a timed initial literal in the problems).
(define (domain battery-delivery)
  (:requirements :typing :durative-actions :duration-inequalities :numeric-fluents
                 :timed-initial-literals :negative-preconditions :equality)
  (:types robot place parcel)
  (:predicates (at ?r - robot ?p - place)
               (parcel-at ?x - parcel ?p - place)
               (holding ?r - robot ?x - parcel)
               (free ?r - robot)
               (charger ?p - place)
               (shop-open))
  (:functions (distance ?a ?b - place)
              (speed ?r - robot)
              (battery ?r - robot)
              (capacity ?r - robot)
              (charge-rate)
              (drain ?r - robot))
  (:durative-action move
    :parameters (?r - robot ?from ?to - place)
    :duration (= ?duration (/ (distance ?from ?to) (speed ?r)))
    :condition (and (at start (at ?r ?from))
                    (at start (not (= ?from ?to)))
                    (at start (>= (battery ?r) (* (drain ?r) (distance ?from ?to)))))
    :effect (and (at start (not (at ?r ?from)))
                 (at end (at ?r ?to))
                 (at end (decrease (battery ?r) (* (drain ?r) (distance ?from ?to))))))
  (:durative-action charge
    :parameters (?r - robot ?p - place)
    :duration (and (>= ?duration 0.5)
                   (<= ?duration (/ (- (capacity ?r) (battery ?r)) (charge-rate))))
    :condition (and (at start (charger ?p))
                    (over all (at ?r ?p)))
    :effect (at end (increase (battery ?r) (* ?duration (charge-rate)))))
  (:durative-action pick
    :parameters (?r - robot ?x - parcel ?p - place)
    :duration (= ?duration 2)
    :condition (and (at start (parcel-at ?x ?p)) (at start (free ?r))
                    (over all (at ?r ?p)) (over all (shop-open)))
    :effect (and (at start (not (parcel-at ?x ?p))) (at start (not (free ?r)))
                 (at end (holding ?r ?x))))
  (:durative-action drop
    :parameters (?r - robot ?x - parcel ?p - place)
    :duration (= ?duration 1)
    :condition (and (at start (holding ?r ?x)) (over all (at ?r ?p)))
    :effect (and (at end (not (holding ?r ?x))) (at end (free ?r))
                 (at end (parcel-at ?x ?p)))))
